# slipsim identify: contact parameters fitted to campaign_B.csv (paper eqs. 32-33)
# RMSE of omega_hat 0.05754 rad/s over 917216 samples, 1342 manoeuvres
# Use as a diagram's contact set, e.g.  shared: {contact: &contact {mu: ..., ...}}
# (block parameter names and SI units; zeta stays at its default 0.6354)
mu: 0.80829688    # 1
beta_a: 19996243    # N*s/m^3
sigma0: 29.698756    # N*m/rad
sigma_z: 0.10012908    # N*m*s/rad
delta: 0.0013984642    # m/N^gamma
gamma: 0.32525981    # 1
