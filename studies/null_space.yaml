# The null-space posture term on config/tuned.yaml over 100 s: gains 0 (off, the tuned
# configuration), 0.1, 0.3 and 1 1/s towards the start pose; 100 seeds never used in tuning;
# sigma_min of the Jacobian (commanded joints) and |x~_j(t)| kept at 10 Hz.
#   robot_vib_ctrl study studies/null_space.yaml     -> studies/null_space/
scenario: tuned
set: [run.duration=100, 'controller.null_space.centre=[0.6, 0.4, 0.2, 0.0, 0.0]']
seeds: {start: 100, stop: 200}
grid:
  controller.null_space.gain: [0.0, 0.1, 0.3, 1.0]
series: 10
