# slipsim identify: contact parameters fitted to campaign_B.csv (paper eqs. 32-33)
# RMSE of omega_hat 0.05794 rad/s over 917216 samples, 1342 manoeuvres
# Use as a diagram's contact set, e.g.  shared: {contact: &contact {mu: ..., ...}}
# (block parameter names and SI units; zeta stays at its default 0.6354)
mu: 0.80780197    # 1
beta_a: 19959955    # N*s/m^3
sigma0: 29.75686    # N*m/rad
sigma_z: 0.091295712    # N*m*s/rad
delta: 0.0014146709    # m/N^gamma
gamma: 0.31974633    # 1
