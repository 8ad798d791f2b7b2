# config/tuned.yaml at 1 kHz and 500 Hz (one period of delay each), 25 s and 100 s runs, with
# and without the null-space posture term; 100 seeds never used in tuning; |x~_j(t)| and
# sigma_min of the Jacobian kept at 10 Hz.
#   robot_vib_ctrl study studies/tuned_rates.yaml    -> studies/tuned_rates/
scenario: tuned
seeds: {start: 100, stop: 200}
cases:
  - {name: 1 kHz 25 s}
  - {name: 500 Hz 25 s, run.control_rate: 500.0, run.record_rate: 500.0}
  - {name: 1 kHz 100 s, run.duration: 100.0}
  - {name: 1 kHz 100 s null-space, run.duration: 100.0, controller.null_space.gain: 1.0,
     controller.null_space.centre: [0.6, 0.4, 0.2, 0.0, 0.0]}
  - {name: 1 kHz 25 s null-space, controller.null_space.gain: 1.0,
     controller.null_space.centre: [0.6, 0.4, 0.2, 0.0, 0.0]}
series: 10
