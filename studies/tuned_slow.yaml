# config/tuned.yaml at control rates below the 1 kHz it was tuned for (one period of delay
# each), with the task gain varrho0 as tuned, halved, quartered and divided by 8, nothing else
# changed: how slow a ROS loop can be before the gains are past its sampled-stability limit,
# and what gain a slower loop needs; 100 seeds never used in tuning.  (The metrics do not
# depend on run.record_rate: they are taken in the loop.)
#   robot_vib_ctrl study studies/tuned_slow.yaml     -> studies/tuned_slow/
scenario: tuned
seeds: {start: 100, stop: 200}
grid:
  run.control_rate: [500.0, 250.0, 200.0, 125.0]
  controller.varrho0: [35.68230605918556, 17.84115302959278, 8.92057651479639,
                       4.460288257398195]
