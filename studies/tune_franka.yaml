# Gains of the paper's law for the franka profile (Panda, 1 kHz, one period of delay, strict
# velocity/acceleration/jerk limits: a violation is a reflex), its rate limiter on (as
# libfranka's limitRate: without it the law's first command, a step, is a reflex at 1 ms),
# the V.1 task scaled to the arm (the derived circle).  Objective: the mean over 6 training
# seeds of the steady max_j |x~_j| (last 10 s of 15 s).  Every trial: the command within the
# derived command limit (1.09 rad/s, the scaling acting <= 0.5 s), no reflex, the rate
# limiter acting <= 0.2 s in all (the first steps), at 1 kHz and at half the rate (500 Hz).
#   robot_vib_ctrl tune studies/tune_franka.yaml      -> tuning/tune_franka/best.yaml
scenario: ros
set: [sim_robot.profile=franka, sim_robot.limits.rate_limiter=true, run.duration=15]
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
  firmware_limited_s: 0.2
  firmware_faults: 0
conditions:
  - name: 500Hz
    set: [run.control_rate=500, run.record_rate=500]
    constraints: {steady_max_err: 1.0e-3, cmd_limited_s: 0.5, firmware_limited_s: 0.2,
                  firmware_faults: 0}
pareto: peak_cmd_steady
