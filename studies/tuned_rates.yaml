# config/tuned.yaml at 1 kHz and 500 Hz (one period of delay each), 25 s and 100 s runs;
# 100 seeds never used in tuning; |x~_j(t)| and sigma_min of the Jacobian kept at 10 Hz.
#   robot_vib_ctrl study studies/tuned_rates.yaml    -> studies/tuned_rates/
scenario: tuned
seeds: {start: 100, stop: 200}
cases:
  - {name: 1 kHz 25 s}
  - {name: 500 Hz 25 s, run.control_rate: 500.0, run.record_rate: 500.0}
  - {name: 1 kHz 100 s, run.duration: 100.0}
series: 10
