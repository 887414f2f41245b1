# slipsim identify: contact parameters fitted to campaign_B.csv (paper eqs. 32-33)
# RMSE of omega_hat 0.06178 rad/s over 917216 samples, 1342 manoeuvres
# Use as a diagram's contact set, e.g.  shared: {contact: &contact {mu: ..., ...}}
# (block parameter names and SI units; zeta stays at its default 0.6354)
mu: 0.80649775    # 1
beta_a: 19565067    # N*s/m^3
sigma0: 30.007759    # N*m/rad
sigma_z: 0.091400099    # N*m*s/rad
delta: 0.0014609686    # m/N^gamma
gamma: 0.30653731    # 1
