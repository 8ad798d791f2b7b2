# Sec. V.1, the five cases of Figs. 3-5, in the literal "paper" configuration (continuous
# mode, the paper's gains), 20 seeds per case: the continuous mode runs seed by seed, about
# 40 s of CPU per 25 s run: 27 min for the 100 runs on the 2 cores here.
#   robot_vib_ctrl study studies/v1_paper.yaml       -> studies/v1_paper/
scenario: paper
seeds: {start: 100, stop: 120}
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
