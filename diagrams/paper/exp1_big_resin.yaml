# Paper experiment 1 (§6, Figures 10-11): lifting the big resin block.
#
# The block rests upright on the desk and is grasped ABOVE its centre of gravity,
# so the fingers carry its weight but almost no gravitational torque: the CoR
# estimator's c~ saturates at its limit 1.5 (paper: "we saturated the normalized
# CoR to an upper limit of 1.5"). The lift starts at t = 1 s; the controller
# raises the grasp force to about 5 N; S settles at S_a = 0.8. From t = 14 s an
# operator pushes the block by hand (force and torque pulses).
#
# How the load was chosen (analysis/design_loads.py, design_exp1): the paper gives
# no mass. "Almost no" torque: the CoG 0.2 mm beside the grasp axis
# (design_loads.LEVER_ALMOST_ZERO; tau = 0.68 N*mm, a third of the sensor's
# accuracy; virtual CoR at c~ = 3.0, so the estimator saturates at 1.5). Then
# f_t = 3.4084 N per finger gives the quasi-static grasp force (37) f_n = 5.000 N
# (the paper's value) with Table 2's mu = 0.85. Two fingers share the weight:
# m = 2 f_t / g = 0.6949 kg.
# Why not tau = 0 exactly: at tau = 0 the side of the saturated CoR is a
# convention, and the slider (side of the load, sign(0) = +1: c~ = -1.5) and the
# CoR estimator (side of the first loaded sensed sample, whose torque is the
# slider's inertial torque, negative while the load grows; kept while saturated)
# then sit on opposite sides for the whole run: the observer gets y of (20)
# mirrored, with twice the inertial torque as error, and the -2 N*mm twist that
# let the estimator cross over made y jump by 2 x 1.5 rho f_t, an omega_hat spike
# of 0.42 rad/s (S 0 -> 1.2) while the block slid at 0.008 rad/s. With the
# 0.2 mm lever both take the load's side from the first sample.
# Disturbances (not quantified in the paper): half-sine pushes of 0.3-0.5 s,
# forces up to 2 N (about half the load) and torques up to 2 N*mm, chosen so
# the observer sees clear slip peaks without the block being torn out. The
# twists add to the load's torque: one against it (net torque through zero)
# makes the saturated CoR jump to the other side in the slider (c~ = +-1.5, a
# step of 3 rho f_ext in the torque about the CoR) while the estimator keeps its
# side, the same artefact as above.
#
# Lift: 10 cm in 2 s (minimum jerk), 1 s -> 3 s. Sensor: SUNTouch at 500 Hz.
#
# Common choices (the five paper diagrams, unless stated below). The desk carries
# the object until the lift starts; its weight then moves onto the fingers over
# the 2 s of the lift with a minimum-jerk take-over (load.transfer_time = the
# lift's duration: the weight appears as the lift starts and is all on the
# fingers when it ends, where the paper reads its loads). The load block applies
# the weight on a schedule, whereas the real desk keeps carrying what the
# fingers cannot yet hold; with the paper's PI (k_i = 10 N/s per unit S, S <= 1)
# the static force can rise at most k_i (1 - S_a) = 2 N/s, so until it reaches
# the quasi-static force the C_d term carries the rest and, since it only acts
# while the object slides, the lift is a train of small stick-slip bursts (see
# analysis/experiments.py and the issue 5 report). A faster take-over makes
# more of them: with 1 s the full can slips 0.106 mm during the lift, with 2 s
# 0.080 mm. The slider's mass is the object's mass x share (the kg this finger
# carries: inertia about the CoR J + mass c^2, blocks/slider.py R2), J the
# default 7.4e-4 kg*m^2 (the authors' I_o). The sensor is noiseless: the paper
# gives the SUNTouch's accuracy (0.1 N, 2 N*mm), not its noise, and that
# accuracy read as noise (the sensor block's defaults) exceeds the empty can's
# whole friction-torque range (tau_max(0.38 N) = 0.25 N*mm), which the paper's
# hold of the empty can rules out. Controller gains are the paper's (k_p 4,
# k_i 10, S_a 0.8, C_d 10 (s+250)/(s+7)); the rest are the blocks' defaults.

description: paper exp. 1, big resin block grasped above its CoG (Fig. 11)
duration: 25.0          # s
base_step: 0.001        # s: the robot's 1 kHz
seed: 11
solver: {method: bs23, rtol: 1.0e-6, atol: 1.0e-9}

shared:
  contact: &contact
    object: big_resin_block          # Table 2: mu 0.85, beta_A 1.24e7; the rest Table 1
  lift_start: &lift_start 1.0        # s: paper "At t = 1 s, the lift began"

blocks:
  lift:
    type: lift
    dt: 0.001
    params: {t_start: *lift_start, height: 0.1, duration: 2.0}
  load:
    type: load
    params:
      mass: 0.6949                   # kg: f_t = 3.4084 N per finger -> f_n = 5 N (see above)
      l_cog: 0.0002                  # m: grasped 0.2 mm beside the CoG, "almost no" torque (see above)
      supported_until_lift: true
      t_lift: *lift_start
      transfer_time: 2.0             # s: desk -> fingers weight take-over over the lift (see above)
      # operator pushes [t0 (s), duration (s), force (N), torque (N*m)] from t = 14 s
      pulses: [[14.0, 0.4, 2.0, 0.0], [16.0, 0.3, -1.5, 0.0], [18.0, 0.5, 1.5, 0.002], [20.5, 0.4, 0.0, 0.002]]
  slider:
    # J: the default 7.4e-4 kg*m^2 (the authors' I_o); mass: the kg this finger
    # carries (object mass x share), so the inertia about the CoR is J + mass c^2
    type: slider
    params: {<<: *contact, mass: 0.34744}   # kg: 0.6949 x 0.5

  sensor:
    type: sensor
    dt: 0.002
    params: {std_f_t: 0.0, std_tau: 0.0, std_f_n: 0.0}   # noiseless (see the note above)
  cor:
    type: cor_estimator
    dt: 0.002
    params: {<<: *contact, c_tilde_max: 1.5}
  observer:
    type: observer
    dt: 0.002
    params: *contact
  indicator:
    type: slip_indicator
    dt: 0.002
    params: *contact

  mode:                              # 0 = slipping avoidance throughout
    type: constant
    params: {value: 0.0}
  no_pivot:
    type: constant
    params: {value: 0.0}
  pi:
    type: pi_s
    dt: 0.002
    params: {k_p: 4.0, k_i: 10.0, S_a: 0.8}
  cd:
    type: cd_filter
    dt: 0.002
    params: {k_cd: 10.0, z_cd: 250.0, p_cd: 7.0}
  switch:
    type: mode_switch
    dt: 0.002
  sum:
    type: grasp_sum
    dt: 0.002
  ref_filter:
    type: lag
    dt: 0.002
    params: {tau: 0.00318, k: 1.0}   # s: the authors' 50 Hz low-pass of the reference

  gripper:
    type: gripper_controller
    dt: 0.02
    params: {k_f: 10.0}
  finger:
    type: finger
    params: {f0: 0.03}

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
  - switch.f_ns -> pi.f_track
  - pi.f_pi -> switch.f_pi
  - no_pivot.y -> switch.f_pivot
  - cd.f_cd -> switch.f_cd
  - switch.f_ns -> sum.f_ns
  - switch.f_nd -> sum.f_nd
  - sum.f_ref -> ref_filter.u
  - ref_filter.y -> gripper.f_ref
  - gripper.v_cmd -> finger.v_cmd

log:
  - lift
  - load
  - slider
  - sensor
  - cor
  - observer
  - indicator.S
  - pi.f_pi
  - cd.f_cd
  - sum.f_ref
  - finger.f_n

plots:
  - {title: Grasp force, signals: [finger.f_n]}
  - {title: Slippage indicator and CoR, signals: [indicator.S, cor.c_tilde]}
  - {title: Estimated sliding velocity, signals: [observer.omega_hat]}
