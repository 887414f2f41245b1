# slipsim identify: contact parameters fitted to campaign.csv (paper eqs. 32-33)
# RMSE of omega_hat 0.03011 rad/s over 874152 samples, 1342 manoeuvres
# Use as a diagram's contact set, e.g.  shared: {contact: &contact {mu: ..., ...}}
# (block parameter names and SI units; zeta stays at its default 0.6354)
mu: 2.0046069    # 1
beta_a: 3.43e+11    # N*s/m^3
sigma0: 40.414312    # N*m/rad
sigma_z: 1.7843377    # N*m*s/rad
delta: 0.00062352233    # m/N^gamma
gamma: 0.25117786    # 1
