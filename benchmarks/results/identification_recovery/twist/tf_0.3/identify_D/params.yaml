# slipsim identify: contact parameters fitted to campaign_D.csv (paper eqs. 32-33)
# RMSE of omega_hat 0.03079 rad/s over 917216 samples, 1342 manoeuvres
# Use as a diagram's contact set, e.g.  shared: {contact: &contact {mu: ..., ...}}
# (block parameter names and SI units; zeta stays at its default 0.6354)
mu: 1.0003021    # 1
beta_a: 80736703    # N*s/m^3
sigma0: 20.044423    # N*m/rad
sigma_z: 0.017173944    # N*m*s/rad
delta: 0.0024924849    # m/N^gamma
gamma: 0.28075109    # 1
