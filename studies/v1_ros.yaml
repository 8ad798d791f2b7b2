# Sec. V.1, the five cases of Figs. 3-5, in the "ros" configuration (1 kHz, one period of
# delay), over 100 vibration seeds never used in tuning; |x~_j(t)| kept for the bands figure.
#   robot_vib_ctrl study studies/v1_ros.yaml         -> studies/v1_ros/
scenario: ros
seeds: {start: 100, stop: 200}
cases:
  - {name: "varpi=0.001,varrho2=0.01", controller.varpi: 0.001, controller.varrho2: 0.01}
  - {name: "varpi=0.001,varrho2=0.5", controller.varpi: 0.001, controller.varrho2: 0.5}
  - {name: "varpi=0.001,varrho2=1", controller.varpi: 0.001, controller.varrho2: 1.0}
  - {name: "varpi=0.2,varrho2=0.5", controller.varpi: 0.2, controller.varrho2: 0.5}
  - {name: "varpi=2,varrho2=0.5", controller.varpi: 2.0, controller.varrho2: 0.5}
series: 100
groups:
  varrho2: ["varpi=0.001,varrho2=0.01", "varpi=0.001,varrho2=0.5", "varpi=0.001,varrho2=1"]
  varpi: ["varpi=0.001,varrho2=0.5", "varpi=0.2,varrho2=0.5", "varpi=2,varrho2=0.5"]
