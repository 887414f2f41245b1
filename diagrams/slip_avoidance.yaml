# Slipping avoidance (paper Figure 6a): hold an object through a lift.
#
# A small resin block hangs in the fingers, grasped 4 mm off its centre of
# gravity (so gravity also twists it, as in the paper's experiment 2: c~ about
# 0.4), with an initial grasp force of 6 N. The robot lifts it (minimum-jerk,
# 10 cm in 2 s from t = 1 s) while the PI on the slippage indicator adapts the
# grasp force until S settles at its reference S_a = 0.8 (eq. 37: S = 1 is the
# edge of gross slip). At t = 14 s and 18 s an operator pushes the object (a
# force, then a twist); the C_d branch answers the sliding velocity at once.
#
# Copy this file and edit it: every block below is a registry type
# (`slipsim blocks` lists types, signals, parameters and units), every
# connection is "source_block.output -> destination_block.input", and
# `slipsim validate FILE` checks a file without running it. Units are SI
# (N, m, rad, s, N*m). Rates: robot 1 kHz, tactile sensor and controller
# 500 Hz, gripper command 50 Hz, plant and finger continuous.

description: slipping avoidance through a lift (Figure 6a), small resin block grasped off its CoG
duration: 25.0          # s
base_step: 0.001        # s: the fastest rate (robot, 1 kHz); continuous blocks integrate adaptively inside it
seed: 1                 # seeds the sensor noise: same file + seed -> bit-identical results
solver: {method: auto, rtol: 1.0e-5, atol: 1.0e-8}   # the continuous part: see diagrams.SolverOptions

# A place for YAML anchors: parameter sets written once, used by several blocks.
shared:
  contact: &contact                  # fingertip / object contact (blocks/_contact_params.py)
    object: small_resin_block        # Table 2: mu 0.7, beta_A 1.825e7; the rest from Table 1
  f_start: &f_start 6.0              # N: grasp force when the simulation starts

blocks:
  # --- robot and object ---------------------------------------------------
  lift:                              # gripper height z, velocity v, acceleration a
    type: lift
    dt: 0.001                        # iiwa FRI, 1 kHz
    params: {t_start: 1.0, height: 0.1, duration: 2.0}
  load:                              # weight + inertial load on one finger, CoG torque
    type: load
    params:
      mass: 0.35                     # kg
      l_cog: 0.004                   # m: CoG 4 mm from the grasp axis (gravity torque 7 N*mm)
      supported_until_lift: false    # hanging in the fingers from t = 0
      # disturbance pushes: [t0 (s), duration (s), force (N), torque (N*m)]
      pulses: [[14.0, 0.3, 1.5, 0.0], [18.0, 0.3, 0.0, 0.01]]
  slider:                            # the object sliding in the fingers, eqs (1)-(2)
    type: slider
    # J: inertia about the grasp axis (the authors' I_o); mass: what this finger
    # carries (load mass x share), for the m c^2 of a CoR off the contact centre
    params: {<<: *contact, J: 7.4e-4, mass: 0.175}

  # --- sensing and estimation (500 Hz) -------------------------------------
  sensor:                            # SUNTouch: f_t, tau, f_n with seeded noise
    type: sensor
    dt: 0.002
  cor:                               # centre-of-rotation estimator, eqs (13)-(16), (20)
    type: cor_estimator
    dt: 0.002
    # the sensor's torque noise is 0.67 N*mm (1 sigma): the CoR's side is read on
    # tau low-passed over tau_side = 0.1 s (noise 0.066 N*mm) and kept while that
    # is within tau_deadband = 5 sigma of it, so noise cannot flip c~ (and y)
    params: {<<: *contact, c_tilde_max: 1.5, tau_side: 0.1, tau_deadband: 0.00033}
  observer:                          # sliding-velocity observer, eqs (21)-(22), RK4
    type: observer
    dt: 0.002
    params: *contact
  indicator:                         # slippage indicator S, eq. (37)
    type: slip_indicator
    dt: 0.002
    params: *contact

  # --- controller (500 Hz) ---------------------------------------------------
  mode:                              # 0 = slipping avoidance (never pivots here)
    type: constant
    params: {value: 0.0}
  no_pivot:                          # the pivoting input of the mode switch, unused
    type: constant
    params: {value: 0.0}
  pi:                                # PI on S: static grasp force f_ns
    type: pi_s
    dt: 0.002
    params: {k_p: 4.0, k_i: 10.0, S_a: 0.8, f_init: *f_start}
  cd:                                # C_d on the estimated sliding velocity, eq. (36)
    type: cd_filter
    dt: 0.002
    params: {k_cd: 10.0, z_cd: 250.0, p_cd: 7.0}
  switch:                            # Figure 6b switches (avoidance: f_ns = f_pi, f_nd = |f_cd|)
    type: mode_switch
    dt: 0.002
  sum:                               # f_ref = f_ns + f_nd, eq. (34)
    type: grasp_sum
    dt: 0.002
  ref_filter:                        # the authors' 50 Hz low-pass of the force reference
    type: lag
    dt: 0.002
    params: {tau: 0.00318, k: 1.0}   # s: 1 / (2 pi 50 Hz)

  # --- gripper (WSG50) -------------------------------------------------------
  gripper:                           # speed command from the force error, 50 Hz
    type: gripper_controller
    dt: 0.02
    params: {k_f: 10.0}
  finger:                            # speed-commanded finger, pad force k2 x^2
    type: finger
    params: {f0: *f_start}           # N: initial pad force

connections:
  - lift.a -> load.a_lift
  - slider.theta -> load.theta
  - load.f_ext -> slider.f_ext
  - load.tau_ext -> slider.tau_ext
  - finger.f_n -> slider.f_n, sensor.f_n
  - slider.f_t -> sensor.f_t
  - slider.tau -> sensor.tau
  - sensor.f_t_m -> cor.f_t
  - sensor.tau_m -> cor.tau
  - sensor.f_n_m -> cor.f_n, observer.f_n, indicator.f_n, gripper.f_meas
  - cor.y -> observer.y
  - cor.c_tilde -> observer.c_tilde, indicator.c_tilde
  - observer.z_hat -> indicator.z_hat
  - observer.omega_hat -> cd.omega_hat
  - indicator.S -> pi.S
  - mode.y -> pi.mode, switch.mode
  - switch.f_ns -> pi.f_track        # bumpless transfer (state update only: no algebraic loop)
  - pi.f_pi -> switch.f_pi
  - no_pivot.y -> switch.f_pivot
  - cd.f_cd -> switch.f_cd
  - switch.f_ns -> sum.f_ns
  - switch.f_nd -> sum.f_nd
  - sum.f_ref -> ref_filter.u
  - ref_filter.y -> gripper.f_ref
  - gripper.v_cmd -> finger.v_cmd

# Logged signals (default: every output of every block). Here: the ones worth keeping.
log:
  - lift
  - load.f_ext
  - load.tau_ext
  - slider
  - sensor
  - cor.c_tilde
  - observer
  - indicator.S
  - pi.f_pi
  - cd.f_cd
  - sum.f_ref
  - gripper.v_cmd
  - finger.f_n

# Figure panels for `slipsim run` (units come from the registry; torques in N*mm).
plots:
  - {title: Robot lift, signals: [lift.z]}
  - {title: Grasp force, signals: [finger.f_n, sum.f_ref, pi.f_pi]}
  - {title: Load on the finger, signals: [load.f_ext, sensor.f_t_m]}
  - {title: Torque, signals: [load.tau_ext, sensor.tau_m]}
  - {title: Slippage indicator, signals: [indicator.S]}
  - {title: Sliding velocity, signals: [slider.omega, observer.omega_hat]}
  - {title: Centre of rotation, signals: [slider.c_tilde, cor.c_tilde]}
