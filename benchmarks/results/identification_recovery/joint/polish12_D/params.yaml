# slipsim identify: contact parameters fitted to D_noise.csv (paper eqs. 32-33)
# RMSE of omega_hat 0.02912 rad/s over 917216 samples, 1342 manoeuvres
# Use as a diagram's contact set, e.g.  shared: {contact: &contact {mu: ..., ...}}
# (block parameter names and SI units; zeta stays at its default 0.6354)
mu: 1.0003623    # 1
beta_a: 80880405    # N*s/m^3
sigma0: 20.03948    # N*m/rad
sigma_z: 0.019547046    # N*m*s/rad
delta: 0.002490947    # m/N^gamma
gamma: 0.2808292    # 1
