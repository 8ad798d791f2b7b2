# Gains of the paper's law for the rsi_egm profile (UR10e, 250 Hz, four periods of delay:
# 16 ms), the V.1 task scaled to the arm (the derived circle).  Objective: the mean over 6
# training seeds of the steady max_j |x~_j| (last 10 s of 15 s).  Every trial: the command
# within the derived command limit (the scaling acting <= 0.5 s), never changed by the
# firmware (no shaping, no stop), at 250 Hz and at half the rate (125 Hz, four periods:
# 32 ms of delay), where it must stay bounded (<= 1e-2 m: no trial of a first tuning stayed
# below 1e-3 m there; the steady error at 250 Hz is >= 1.6e-3 m with or without that
# condition, the 16 ms of delay against the vibration).
#   robot_vib_ctrl tune studies/tune_rsi_egm.yaml     -> tuning/tune_rsi_egm/best.yaml
scenario: ros
set: [sim_robot.profile=rsi_egm, run.duration=15]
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
  cmd_limited_s: 0.5
  firmware_limited_s: 0.0
  firmware_faults: 0
conditions:
  - name: 125Hz
    set: [run.control_rate=125, run.record_rate=125]
    constraints: {steady_max_err: 1.0e-2, cmd_limited_s: 0.5, firmware_limited_s: 0.0,
                  firmware_faults: 0}
pareto: peak_cmd_steady
