# slipsim identify: contact parameters fitted to B_nonoise.csv (paper eqs. 32-33)
# RMSE of omega_hat 0.06031 rad/s over 917216 samples, 1342 manoeuvres
# Use as a diagram's contact set, e.g.  shared: {contact: &contact {mu: ..., ...}}
# (block parameter names and SI units; zeta stays at its default 0.6354)
mu: 0.8001365    # 1
beta_a: 19932985    # N*s/m^3
sigma0: 30.003818    # N*m/rad
sigma_z: 0.10007254    # N*m*s/rad
delta: 0.0015014234    # m/N^gamma
gamma: 0.29946698    # 1
