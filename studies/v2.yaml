# Sec. V.2: the proposed controller (config/tuned.yaml), the baseline [15] (the
# reconstruction of config/compare15.yaml, with its own gains) and resolved rate, on the same
# robot, task and 100 vibration seeds never used in tuning.
#   robot_vib_ctrl study studies/v2.yaml             -> studies/v2/
scenario: tuned
seeds: {start: 100, stop: 200}
cases:
  - {name: proposed}
  - name: "[15]"
    controller.type: wang_observer
    controller.gamma: [5.0, 5.0, 10.0]
    controller.Gamma_d: 1.0
    controller.Lambda: 0.01
    controller.Lambda_I: 0.2
    controller.a_hat_d0: 0.0
    controller.w_hat_I0: 2.0
    controller.bias: true
    controller.w_hat_I_min: 0.01
    controller.w_hat_I_max: 100.0
    controller.pinv_damping: 0.0
    controller.command_limit: 0.0
  - {name: resolved_rate, controller.type: resolved_rate}
series: 100
