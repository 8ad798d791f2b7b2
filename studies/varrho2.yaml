# The "ros" configuration (1 kHz, one period of delay) over 20 vibration seeds: the
# steady error against the robust gain varrho2 of (20), (26), beside the resolved-rate
# baseline on the same robot and seeds.
#   robot_vib_ctrl study studies/varrho2.yaml        -> studies/varrho2/
scenario: ros
seeds: {start: 0, stop: 20}
cases:
  - {controller.varrho2: 0.01}
  - {controller.varrho2: 0.1}
  - {controller.varrho2: 0.5}
  - {controller.varrho2: 2.0}
  - {name: resolved_rate, controller.type: resolved_rate}
