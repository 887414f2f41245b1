# slipsim identify: contact parameters fitted to campaign_D.csv (paper eqs. 32-33)
# RMSE of omega_hat 0.02912 rad/s over 917216 samples, 1342 manoeuvres
# Use as a diagram's contact set, e.g.  shared: {contact: &contact {mu: ..., ...}}
# (block parameter names and SI units; zeta stays at its default 0.6354)
mu: 1.0003873    # 1
beta_a: 80589681    # N*s/m^3
sigma0: 20.053684    # N*m/rad
sigma_z: 0.019763766    # N*m*s/rad
delta: 0.0024961476    # m/N^gamma
gamma: 0.27990869    # 1
