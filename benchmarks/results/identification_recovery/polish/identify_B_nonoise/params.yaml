# slipsim identify: contact parameters fitted to campaign_B_nonoise.csv (paper eqs. 32-33)
# RMSE of omega_hat 0.19205 rad/s over 917216 samples, 1342 manoeuvres
# Use as a diagram's contact set, e.g.  shared: {contact: &contact {mu: ..., ...}}
# (block parameter names and SI units; zeta stays at its default 0.6354)
mu: 1.189045    # 1
beta_a: 26945.071    # N*s/m^3
sigma0: 17.469731    # N*m/rad
sigma_z: 0.19448082    # N*m*s/rad
delta: 0.0010087152    # m/N^gamma
gamma: 0.028636552    # 1
