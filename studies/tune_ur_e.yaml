# Gains of the paper's law for the ur_e profile (UR5e, 500 Hz, one period of delay), the
# V.1 task scaled to the arm (the derived circle).  Objective: the mean over 6 training seeds
# of the steady max_j |x~_j| (last 10 s of 15 s).  Every trial must keep the command within
# the derived command limit (1.57 rad/s, the scaling acting <= 0.5 s, the initial transient)
# and never be changed by the firmware (no shaping, no stop), at 500 Hz and at half the rate
# (250 Hz, one period of delay): a first tuning without that condition chattered at 250 Hz
# and, on one held-out seed in 100, at 500 Hz too.  The best point is checked on 20
# held-out seeds; studies/tuned_ur_e.yaml checks it on 100 more.
#   robot_vib_ctrl tune studies/tune_ur_e.yaml        -> tuning/tune_ur_e/best.yaml
scenario: ros
set: [sim_robot.profile=ur_e, run.duration=15]
train_seeds: [0, 1, 2, 3, 4, 5]
test_seeds: {start: 1000, stop: 1020}
sampler: tpe
sampler_seed: 0
trials: 60
params:
  controller.varrho0: {}
  controller.varrho1: {}
  controller.varrho2: {}
  controller.Upsilon_hat0: {}
  controller.eps: {}
  controller.lambda4: {}
objective: steady_max_err
constraints:
  peak_cmd: 1.5707963267948966
  cmd_limited_s: 0.5
  firmware_limited_s: 0.0
  firmware_faults: 0
conditions:
  - name: 250Hz
    set: [run.control_rate=250, run.record_rate=250]
    constraints: {steady_max_err: 1.0e-3, cmd_limited_s: 0.5, firmware_limited_s: 0.0,
                  firmware_faults: 0}
pareto: peak_cmd_steady
