# config/tuned.yaml at 500 Hz with one period of delay: as tuned (its command sits at the
# 1.1 rad/s limit for most of the run, a sampled limit cycle the scaling bounds), and with the
# task gain varrho0 halved and quartered; 100 seeds never used in tuning.
#   robot_vib_ctrl study studies/tuned_500hz.yaml    -> studies/tuned_500hz/
scenario: tuned
set: [run.control_rate=500, run.record_rate=500]
seeds: {start: 100, stop: 200}
grid:
  controller.varrho0: [16.19772788307024, 8.09886394153512, 4.04943197076756]
