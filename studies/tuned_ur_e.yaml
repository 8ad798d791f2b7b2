# config/tuned_ur_e.yaml on 100 vibration seeds never used in tuning (tuning: 0-5 and
# 1000-1019): 25 s at the profile's own rate (500 Hz, one period of delay), 100 s, and half
# the rate (250 Hz) with the same gains.
#   robot_vib_ctrl study studies/tuned_ur_e.yaml        -> studies/tuned_ur_e/
scenario: tuned_ur_e
seeds: {start: 2000, stop: 2100}
cases:
  - {name: 500 Hz, run.duration: 25.0}
  - {name: 500 Hz 100 s, run.duration: 100.0}
  - {name: 250 Hz, run.duration: 25.0, run.control_rate: 250.0}
