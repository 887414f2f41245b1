# Slipping avoidance + pivoting (paper Figure 6b): a bottle swings in the fingers.
#
# The same loop as slip_avoidance.yaml plus the pivoting branch: a plastic
# bottle hangs in the fingers grasped 8 mm off its centre of gravity, so
# gravity twists it (about 14 N*mm, as in the paper's experiment 3). At
# t_pivot = 11.5 s the supervisor switches to pivoting: the pivoting filter
# replaces the PI and lowers the grasp force exponentially (time constant tau_p)
# so the bottle rotates toward the vertical under its own weight. As it nears
# the vertical the gravity torque vanishes, the centre of rotation moves away
# (|c~| > 1: the object would now translate) and the supervisor switches back
# to slipping avoidance, which catches and holds the bottle (S back to 0.8).
#
# Copy this file and edit it: every block below is a registry type
# (`slipsim blocks` lists types, signals, parameters and units), every
# connection is "source_block.output -> destination_block.input", and
# `slipsim validate FILE` checks a file without running it. Units are SI
# (N, m, rad, s, N*m). Rates: robot 1 kHz, tactile sensor and controller
# 500 Hz, gripper command 50 Hz, plant and finger continuous.

description: slipping avoidance and pivoting (Figure 6b), plastic bottle grasped off its CoG
duration: 20.0          # s
base_step: 0.001        # s: the fastest rate (robot, 1 kHz); continuous blocks integrate adaptively inside it
seed: 1                 # seeds the sensor noise: same file + seed -> bit-identical results
solver: {method: auto, rtol: 1.0e-5, atol: 1.0e-8}   # the continuous part: see diagrams.SolverOptions

# A place for YAML anchors: parameter sets written once, used by several blocks.
shared:
  contact: &contact                  # fingertip / object contact (blocks/_contact_params.py)
    object: plastic_bottle           # Table 2: mu 0.85, beta_A 1.963e7; the rest from Table 1
  f_start: &f_start 14.0             # N: grasp force when the simulation starts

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
      l_cog: 0.008                   # m: CoG 8 mm from the grasp axis (gravity torque 14 N*mm)
      supported_until_lift: false    # hanging in the fingers from t = 0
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
    # tau_deadband: the sensor's torque noise is 0.67 N*mm (1 sigma); while |tau|
    # is within 5 sigma the CoR keeps its side, so noise cannot flip c~ (and y)
    params: {<<: *contact, c_tilde_max: 1.5, tau_deadband: 0.0033}
  observer:                          # sliding-velocity observer, eqs (21)-(22), RK4
    type: observer
    dt: 0.002
    params: *contact
  indicator:                         # slippage indicator S, eq. (37)
    type: slip_indicator
    dt: 0.002
    params: *contact

  # --- controller (500 Hz) ---------------------------------------------------
  supervisor:                        # mode: 0 = slipping avoidance, 1 = pivoting
    type: supervisor
    dt: 0.002
    params: {t_pivot: 11.5, c_end: 1.0, t_min: 0.5}   # pivot from 11.5 s until |c~| > 1 (after >= 0.5 s)
  pivot:                             # pivoting filter: the grasp force decays with tau_p at S = 1
    type: pivot_filter
    dt: 0.002
    # tau_p = 2 s (not in the paper; the authors' ROS code used ~0.5 s): with the
    # Table 2 bottle (small beta_A, so little viscous braking) 0.5 s drops the
    # force so fast that the bottle swings at ~3.7 rad/s and is caught at the
    # 80 N force limit; 2 s keeps the swing at ~1.6 rad/s
    params: {tau_p: 2.0, S_p: 1.1}
  pi:                                # PI on S: static grasp force f_ns
    type: pi_s
    dt: 0.002
    params: {k_p: 4.0, k_i: 10.0, S_a: 0.8, f_init: *f_start}
  cd:                                # C_d on the estimated sliding velocity, eq. (36)
    type: cd_filter
    dt: 0.002
    # mode_input: reset while pivoting (f_nd is out of the loop), restart from rest after
    params: {k_cd: 10.0, z_cd: 250.0, p_cd: 7.0, mode_input: true}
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
  - supervisor.mode -> pi.mode, pivot.mode, switch.mode, cd.mode
  - cor.c_tilde -> supervisor.c_tilde
  - indicator.S -> pivot.S
  - switch.f_ns -> pivot.f_track     # the filter starts from the force applied (bumpless)
  - switch.f_ns -> pi.f_track        # bumpless transfer (state update only: no algebraic loop)
  - pi.f_pi -> switch.f_pi
  - pivot.f_pivot -> switch.f_pivot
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
  - load.phi
  - slider
  - sensor
  - cor.c_tilde
  - observer
  - indicator.S
  - pi.f_pi
  - pivot.f_pivot
  - supervisor.mode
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
  - {title: Mode (1 = pivoting), signals: [supervisor.mode]}
  - {title: Object rotation, signals: [slider.theta, load.phi]}
  - {title: Sliding velocity, signals: [slider.omega, observer.omega_hat]}
  - {title: Centre of rotation, signals: [slider.c_tilde, cor.c_tilde]}
