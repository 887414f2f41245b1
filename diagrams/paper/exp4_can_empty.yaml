# Paper experiment 4 (§6, Figures 16-17), second repetition: lifting the EMPTY
# aluminium can.
#
# Same grasp as the full can; the paper measured a tangential load of 0.24 N and
# "almost zero" torque, and the controller held the can with 0.32 N.
#
# How the load was chosen (analysis/design_loads.py, design_exp4): the paper's
# loads are used as given. f_t = 0.24 N per finger: m = 2 f_t / g = 0.04893 kg;
# "almost zero" torque: the CoG 0.2 mm beside the grasp axis (as exp. 1,
# design_loads.LEVER_ALMOST_ZERO; tau = 0.048 N*mm, virtual CoR c~ = 1.68), so
# c~ saturates at 1.5. The model's quasi-static grasp force (37) at S = 0.8 is
# then 0.416 N (0.380 N with tau = 0). The paper's 0.32 N cannot come out of its
# own model at S = 0.8: 0.32 N = f_t / mu is the Coulomb limit (S ~ 1).
# Why not tau = 0 exactly: see exp1_big_resin.yaml (the slider and the CoR
# estimator then take opposite sides of the saturated CoR); with tau = 0 S
# reached 1.39-2.0 during the lift (slip bursts at f_n < 0.1 N, where the
# slider's inertial wrench is comparable to the load, pulled the estimator's c~
# inside 1.5 on the wrong side), with the lever 1.04.
#
# Lift: 10 cm in 2 s (minimum jerk), 1 s -> 3 s.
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

description: paper exp. 4, aluminium can, empty (Fig. 17)
duration: 16.0          # s
base_step: 0.001        # s: the robot's 1 kHz
seed: 42
solver: {method: bs23, rtol: 1.0e-6, atol: 1.0e-9}

shared:
  contact: &contact
    object: aluminum_can             # Table 2: mu 0.75, beta_A 2.121e7; the rest Table 1
  lift_start: &lift_start 1.0        # s

blocks:
  lift:
    type: lift
    dt: 0.001
    params: {t_start: *lift_start, height: 0.1, duration: 2.0}
  load:
    type: load
    params:
      mass: 0.04893                  # kg: f_t = 0.24 N per finger (reported)
      l_cog: 0.0002                  # m: torque "almost zero" (reported): 0.2 mm (see above)
      supported_until_lift: true
      t_lift: *lift_start
      transfer_time: 2.0             # s: desk -> fingers weight take-over over the lift (see above)
  slider:
    type: slider
    params: {<<: *contact, mass: 0.024465}   # kg: object mass x share, 0.04893 x 0.5 (J: the default)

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
