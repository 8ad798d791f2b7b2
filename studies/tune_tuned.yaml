# The search behind config/tuned.yaml: the paper's Sec. V.1 robot and task as a ROS user runs
# it (the "ros" configuration: 1 kHz, one period of delay, the datasheet DH table in the
# controller), commands scaled to max|qd_ci| <= 1.1 rad/s (the paper's peak), the scaling
# allowed to act in the initial transient only (<= 1.5 s in all).  Objective: the mean over
# 4 training seeds of the steady max_j |x~_j| (last 10 s of 15 s).  Every trial must also
# pass at 500 Hz with one period of delay: bounded, below 1e-3 m, and with a clean command
# (the scaling acting <= 1.5 s in all, and the steady command within 0.8 rad/s; a clean
# 1 kHz command peaks at ~0.57 rad/s there, one chattering past the 500 Hz sampled-stability
# limit at the 1.1 rad/s limit).
#   robot_vib_ctrl tune studies/tune_tuned.yaml      -> tuning/tune_tuned/best.yaml (~15 min)
scenario: ros
set: [run.duration=15, controller.command_limit=1.1]
train_seeds: [0, 1, 2, 3]
test_seeds: {start: 1000, stop: 1020}
sampler: tpe
sampler_seed: 0
trials: 60
params:
  controller.varrho0: {}
  controller.varrho1: {}
  controller.varrho2: {}
objective: steady_max_err
constraints:
  peak_cmd: 1.1
  cmd_limited_s: 1.5
conditions:
  - name: 500Hz
    set: [run.control_rate=500, run.record_rate=500]
    constraints: {steady_max_err: 1.0e-3, cmd_limited_s: 1.5, peak_cmd_steady: 0.8}
# every peak after 10 ms is the 1.1 rad/s limit (the initial transient): the front is drawn
# against the steady command instead
pareto: peak_cmd_steady
