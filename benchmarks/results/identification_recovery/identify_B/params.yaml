# slipsim identify: contact parameters fitted to campaign_B.csv (paper eqs. 32-33)
# RMSE of omega_hat 0.05823 rad/s over 917216 samples, 1342 manoeuvres
# Use as a diagram's contact set, e.g.  shared: {contact: &contact {mu: ..., ...}}
# (block parameter names and SI units; zeta stays at its default 0.6354)
mu: 0.80695069    # 1
beta_a: 20088721    # N*s/m^3
sigma0: 29.812052    # N*m/rad
sigma_z: 0.091194567    # N*m*s/rad
delta: 0.0014266113    # m/N^gamma
gamma: 0.31591568    # 1
