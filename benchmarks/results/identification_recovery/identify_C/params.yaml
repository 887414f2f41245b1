# slipsim identify: contact parameters fitted to campaign_C.csv (paper eqs. 32-33)
# RMSE of omega_hat 0.00208 rad/s over 917216 samples, 1342 manoeuvres
# Use as a diagram's contact set, e.g.  shared: {contact: &contact {mu: ..., ...}}
# (block parameter names and SI units; zeta stays at its default 0.6354)
mu: 0.35449277    # 1
beta_a: 9.9842442e+08    # N*s/m^3
sigma0: 4.9359267    # N*m/rad
sigma_z: 0.048588718    # N*m*s/rad
delta: 0.0030011183    # m/N^gamma
gamma: 0.11969486    # 1
