# slipsim identify: contact parameters fitted to campaign_B.csv (paper eqs. 32-33)
# RMSE of omega_hat 0.05794 rad/s over 917216 samples, 1342 manoeuvres
# Use as a diagram's contact set, e.g.  shared: {contact: &contact {mu: ..., ...}}
# (block parameter names and SI units; zeta stays at its default 0.6354)
mu: 0.80779816    # 1
beta_a: 19959942    # N*s/m^3
sigma0: 29.756897    # N*m/rad
sigma_z: 0.091299407    # N*m*s/rad
delta: 0.0014146858    # m/N^gamma
gamma: 0.31974584    # 1
