# config/tuned_franka.yaml on 100 vibration seeds never used in tuning (tuning: 0-5 and
# 1000-1019): 25 s at the profile's own rate (1 kHz, one period of delay), 100 s, and half
# the rate (500 Hz) with the same gains.
#   robot_vib_ctrl study studies/tuned_franka.yaml      -> studies/tuned_franka/
scenario: tuned_franka
seeds: {start: 2000, stop: 2100}
cases:
  - {name: 1 kHz, run.duration: 25.0}
  - {name: 1 kHz 100 s, run.duration: 100.0}
  - {name: 500 Hz, run.duration: 25.0, run.control_rate: 500.0}
