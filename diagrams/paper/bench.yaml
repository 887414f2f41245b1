# The paper's sliding bench (Section 4, Figure 4): one manoeuvre of the data
# collection behind Figure 5. A robot presses the slider against the fingertip
# at a constant normal force and loads it (bench_load: ramp, reversal, breakaway
# or vibration, blocks/paper/bench.py); the slider plant (1)-(2) slides; the
# tactile sensor samples the friction wrench at 500 Hz (seeded noise); the
# plant's omega is the noiseless ground truth.
#
# analysis/paper/campaign.py (slipsim campaign) runs this diagram through
# diagrams.batch, one case per manoeuvre (the load's parameters and a seed), with
# the duration of each group of manoeuvres set from their load phases. The
# slider saturates its CoR at 1.5, as the identified CoR estimator does (not at
# the slider's Coulomb default of 10). The values below are one ramp at 2 N.

description: the paper's sliding bench (section 4), one manoeuvre
duration: 1.2           # s: rest 0.1, load phase 0.7, release 0.15, rest 0.25
base_step: 0.002        # s: the sensor's 500 Hz
seed: 0
solver: {method: auto, rtol: 1.0e-6, atol: 1.0e-9}   # omega within 1e-5 of its peak of rtol 1e-7, 1.6x less CPU

blocks:
  bench:
    type: bench_load
    params: {kind: 0, f_n: 2.0, f_dir: 0.5, tau_dir: 0.001, a_peak: 1.2, a_break: 1.0, t_ramp: 0.7}
  slider:
    type: slider
    params: {c_tilde_max: 1.5}
  sensor:
    type: sensor
    dt: 0.002

connections:
  - bench.f_ext -> slider.f_ext
  - bench.tau_ext -> slider.tau_ext
  - bench.f_n -> slider.f_n, sensor.f_n
  - slider.f_t -> sensor.f_t
  - slider.tau -> sensor.tau

log:
  - bench
  - slider.omega
  - slider.c_tilde
  - sensor

plots:
  - {title: Load, signals: [bench.f_ext, sensor.f_t_m]}
  - {title: Torque, signals: [bench.tau_ext, sensor.tau_m]}
  - {title: Sliding velocity, signals: [slider.omega]}
