# slipsim identify: contact parameters fitted to B_nonoise.csv (paper eqs. 32-33)
# RMSE of omega_hat 0.06026 rad/s over 917216 samples, 1342 manoeuvres
# Use as a diagram's contact set, e.g.  shared: {contact: &contact {mu: ..., ...}}
# (block parameter names and SI units; zeta stays at its default 0.6354)
mu: 0.80023808    # 1
beta_a: 19914561    # N*s/m^3
sigma0: 29.997037    # N*m/rad
sigma_z: 0.100096    # N*m*s/rad
delta: 0.0015000533    # m/N^gamma
gamma: 0.29984085    # 1
