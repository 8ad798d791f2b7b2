# Tune the paper's gains for the "ros" configuration (1 kHz, one period of delay), with the
# controller's command scaling off so that the law itself must keep max|qd_c| <= 1.5 rad/s:
# the mean steady max|x~_j| over 4 training seeds, no divergence; the best point checked on
# 20 held-out seeds.
#   robot_vib_ctrl tune studies/tune_ros.yaml        -> tuning/tune_ros/
scenario: ros
set: [run.duration=15, controller.command_limit=0]
train_seeds: [0, 1, 2, 3]
test_seeds: {start: 1000, stop: 1020}
sampler: tpe
sampler_seed: 0
trials: 40
params:
  controller.varrho0: {}
  controller.varrho1: {}
  controller.varrho2: {}
objective: steady_max_err
constraints:
  peak_cmd: 1.5
