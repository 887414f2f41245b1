# slipsim identify: contact parameters fitted to campaign_A.csv (paper eqs. 32-33)
# RMSE of omega_hat 0.02194 rad/s over 917216 samples, 1342 manoeuvres
# Use as a diagram's contact set, e.g.  shared: {contact: &contact {mu: ..., ...}}
# (block parameter names and SI units; zeta stays at its default 0.6354)
mu: 0.60369657    # 1
beta_a: 3.0306633e+08    # N*s/m^3
sigma0: 8.1556795    # N*m/rad
sigma_z: 0.29830165    # N*m*s/rad
delta: 0.0021972439    # m/N^gamma
gamma: 0.19921221    # 1
