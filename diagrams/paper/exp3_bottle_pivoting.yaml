# Paper experiment 3 (§6, Figures 14-15): lifting a plastic bottle far from its
# CoG, then pivoting it to the vertical in the fingers.
#
# The bottle lies knocked over on the desk and is grasped off its centre of
# gravity, so the fingers carry its weight and a gravitational torque. The robot
# lifts it (paper: "after the lift (t = 6 s)"); the slipping-avoidance loop
# settles. At t = 11.5 s the supervisor switches to pivoting: the pivoting
# filter replaces the PI and the grasp force decreases exponentially, the bottle
# swings toward the vertical (phi -> 0), the gravity torque falls, c~ rises, and
# when |c~| > 1 (paper: t = 16 s) slipping avoidance takes over again.
#
# How the load was chosen (analysis/design_loads.py, design_exp3): the paper
# reports three numbers for the hold after the lift: torque 15 N*mm, c~ = 0.3
# and grasp force 16 N. Under the paper's own model (13)-(14), (37) no load has
# all three (design_loads.bottle_consistency): for c~ = 0.3 and f_n = 16 N the
# torque would be 23.2 N*mm; for 15 N*mm and 16 N, c~ would be 0.73. We keep the
# two numbers that are loads or drive the experiment: tau = 15 N*mm (reported
# load) and c~ = 0.3 (why pivoting is possible). (14) then fixes f_t = 2.5132 N
# per finger, i.e. m = 2 f_t / g = 0.5124 kg, lever l_cog = tau / f_t = 5.968 mm
# with the lever horizontal (phi0 = pi/2, bottle lying down), and the model's
# grasp force is 11.3 N, not 16 N (reported as such in the summary).
#
# Lift: 10 cm in 2 s from t = 4 s (ends at 6 s, as the paper). Slider inertia
# J = 7.4e-4 kg*m^2 (the authors' I_o, the default): pivoting is a rotation about
# the grasp axis; mass = 0.5124 x 0.5 kg (the share this finger carries).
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
#
# Start in the fingers (this diagram only; the others use the desk take-over).
# With the desk take-over the bottle is not held by the time pivoting starts:
# its quasi-static force is 11.3 N and the paper's PI raises the static force
# at most k_i (1 - S_a) = 2 N/s (about 1 N/s at the mean S of 0.9 reached), so
# for the 5.5 s from the lift to the hold window the C_d term carries the
# difference in stick-slip bursts (f_ref 7 -> 16 N every ~0.27 s: C_d's pole
# 1/7 s plus the 50 Hz gripper loop's 0.1 s lag); in the hold window
# (9.5-11.4 s) S is 0.95 +- 0.03 and the force 13 % below the quasi-static
# force (transfer 2 s; 1 s: the same, 13 %), and the bottle has turned 8-15 deg
# before pivoting starts. So the bottle is held from t = 0 at about 1.2x its
# hold force (finger.f0, pi.f_init) and the controller lowers the grip to the
# least that holds; the lift (inertial load) follows.
#
# Pivoting (this diagram). No nudge: since the bristle bound (blocks/slider.py,
# R3) a release at rest breaks away by itself. tau_p and S_p are not in the
# paper; S_p = 1.1, and tau_p = 3.8 s is chosen to reproduce what the paper does
# report, the end of pivoting at t ~ 16 s (this run: 15.9 s; the bottle swings
# at up to 1.0 rad/s and the catch peaks at 23 N). The authors' 0.5 s (DESIGN 4.6) now pivots too (ends at 12.2 s,
# bottle 9 deg from the vertical) but the bottle arrives at 3.3 rad/s and the
# C_d term, whose state kept filtering omega_hat during pivoting, drives the
# grip to the gripper's 80 N limit when avoidance resumes (2 s: 0.22 rad/s,
# 39 N; see the issue 5 report). The end time grows with tau_p (0.5 s: 12.2 s,
# 2 s: 13.9 s, 3 s: 15.0 s; the paper's 16 s would be tau_p ~ 3.8 s).

description: paper exp. 3, plastic bottle grasped far from its CoG, lifted, pivoted (Fig. 15)
duration: 24.0          # s
base_step: 0.001        # s
seed: 31
solver: {method: bs23, rtol: 1.0e-6, atol: 1.0e-9}

shared:
  contact: &contact
    object: plastic_bottle           # Table 2: mu 0.85, beta_A 1.963e7; the rest Table 1
  lift_start: &lift_start 4.0        # s

blocks:
  lift:
    type: lift
    dt: 0.001
    params: {t_start: *lift_start, height: 0.1, duration: 2.0}
  load:
    type: load
    params:
      mass: 0.5124                   # kg: f_t = 2.5132 N per finger (see above)
      l_cog: 0.005968                # m: tau = 15 N*mm with the lever horizontal
      phi0: 1.5707963267948966       # rad: bottle lying down, lever horizontal
      supported_until_lift: false    # held in the fingers from t = 0 (see the note above)
  slider:
    type: slider
    params: {<<: *contact, mass: 0.2562}   # kg: object mass x share, 0.5124 x 0.5 (J: the default)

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

  supervisor:                        # mode: 0 = slipping avoidance, 1 = pivoting
    type: supervisor
    dt: 0.002
    params: {t_pivot: 11.5, c_end: 1.0, t_min: 0.1}   # paper: pivoting from 11.5 s until c~ > 1
  pivot:
    type: pivot_filter
    dt: 0.002
    params: {tau_p: 3.8, S_p: 1.1}   # s: chosen for the paper's 16 s end, see the note above
  pi:
    type: pi_s
    dt: 0.002
    params: {k_p: 4.0, k_i: 10.0, S_a: 0.8, f_init: 13.0}   # N: start from the initial grip
  cd:
    type: cd_filter
    dt: 0.002
    # mode_input: reset while pivoting (f_nd is out of the loop), restart from rest after
    params: {k_cd: 10.0, z_cd: 250.0, p_cd: 7.0, mode_input: true}
  switch:
    type: mode_switch
    dt: 0.002
  sum:
    type: grasp_sum
    dt: 0.002
  ref_filter:
    type: lag
    dt: 0.002
    params: {tau: 0.00318, k: 1.0}

  gripper:
    type: gripper_controller
    dt: 0.02
    params: {k_f: 10.0}
  finger:
    type: finger
    params: {f0: 13.0}                  # N: initial grip, about 1.2x the hold force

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
  - switch.f_ns -> pivot.f_track
  - switch.f_ns -> pi.f_track
  - pi.f_pi -> switch.f_pi
  - pivot.f_pivot -> switch.f_pivot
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
  - cor.c_tilde
  - observer
  - indicator.S
  - pi.f_pi
  - pivot.f_pivot
  - supervisor.mode
  - cd.f_cd
  - sum.f_ref
  - finger.f_n

plots:
  - {title: Grasp force and torque, signals: [finger.f_n, sensor.tau_m]}
  - {title: Estimated CoR, signals: [cor.c_tilde]}
