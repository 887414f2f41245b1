# slipsim identify: contact parameters fitted to campaign_A.csv (paper eqs. 32-33)
# RMSE of omega_hat 0.02195 rad/s over 917216 samples, 1342 manoeuvres
# Use as a diagram's contact set, e.g.  shared: {contact: &contact {mu: ..., ...}}
# (block parameter names and SI units; zeta stays at its default 0.6354)
mu: 0.60333995    # 1
beta_a: 3.0313164e+08    # N*s/m^3
sigma0: 8.1524804    # N*m/rad
sigma_z: 0.29825723    # N*m*s/rad
delta: 0.0021963592    # m/N^gamma
gamma: 0.19954554    # 1
