# config/tuned_rsi_egm.yaml on 100 vibration seeds never used in tuning (tuning: 0-5 and
# 1000-1019): 25 s at the profile's own rate (250 Hz, four periods of delay), 100 s, half the
# rate (125 Hz) with the same gains, and, to show what limits it, the profile's rate with one
# period of delay instead of four.
#   robot_vib_ctrl study studies/tuned_rsi_egm.yaml      -> studies/tuned_rsi_egm/
scenario: tuned_rsi_egm
seeds: {start: 2000, stop: 2100}
cases:
  - {name: 250 Hz, run.duration: 25.0}
  - {name: 250 Hz 100 s, run.duration: 100.0}
  - {name: 125 Hz, run.duration: 25.0, run.control_rate: 125.0}
  - {name: 250 Hz 1 period of delay, run.duration: 25.0, run.delay_periods: 1}
