# Sec. V.1, the five cases of Figs. 3-5, on config/tuned.yaml (its other gains kept), over
# 100 vibration seeds never used in tuning.
#   robot_vib_ctrl study studies/v1_tuned.yaml       -> studies/v1_tuned/
scenario: tuned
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
