# tuned by robot_vib_ctrl tune: {"controller.varrho0": 35.68230605918556, "controller.varrho1": 5.263470995878728, "controller.varrho2": 0.014821209752016569}
# objective steady_max_err over train_seeds [0, 1, 2, 3]
sim_robot:
  ros__parameters:
    seed: 1
    physics_dt: 0.0005
    initial_q:
    - 0.6
    - 0.4
    - 0.2
    - 0.0
    - 0.0
    gamma_model: paper
    robot:
      joints:
      - joint1
      - joint2
      - joint3
      - joint4
      - joint5
      d:
      - 0.35
      - 0.0
      - 0.0
      - 0.0
      - 0.15
      a:
      - 0.016
      - 0.22
      - 0.22
      - 0.0
      - 0.0
      alpha:
      - 1.5707963267948966
      - 0.0
      - 0.0
      - 1.5707963267948966
      - 0.0
      mass:
      - 2.0
      - 3.0
      - 3.0
      - 1.7
      - 0.8
      com:
      - -0.008
      - -0.175
      - 0.0
      - -0.11
      - 0.0
      - 0.0
      - -0.11
      - 0.0
      - 0.0
      - 0.0
      - 0.0
      - 0.0
      - 0.0
      - 0.0
      - -0.075
      inertia:
      - 0.0008
      - 0.0016
      - 0.0019
      - 0.0006
      - 0.0
      - 0.0
      - 0.0007999
      - 0.0017
      - 0.0017
      - 0.0
      - 0.0
      - 0.0
      - 0.0008
      - 0.0125
      - 0.0125
      - 0.0
      - 0.0
      - 0.0
      - 0.0006
      - 0.0006
      - 0.0003
      - 0.0
      - 0.0
      - 0.0
      - 0.0009
      - 0.0009
      - 0.0002
      - 0.0
      - 0.0
      - 0.0
    inner_loop:
      type: pi
      K_d: 10.0
      K_i: 10.0
    vibration:
      enabled: true
      b:
      - 0.5
      - 0.5
      - 0.5
      power:
      - 2.0
      - 2.0
      - 2.0
      t_c: 0.05
    tracker:
      noise_std: 0.0
    limits:
      velocity: 3.14
      acceleration: 2000.0
      policy: shape
controller:
  ros__parameters:
    type: adaptive_nn
    robot:
      joints:
      - joint1
      - joint2
      - joint3
      - joint4
      - joint5
      d:
      - 0.35
      - 0.0
      - 0.0
      - 0.0
      - 0.15
      a:
      - 0.016
      - 0.22
      - 0.22
      - 0.0
      - 0.0
      alpha:
      - 1.5707963267948966
      - 0.0
      - 0.0
      - 1.5707963267948966
      - 0.0
    locked_joints:
    - joint5
    gamma_model: paper
    varpi: 0.001
    varrho0: 35.68230605918556
    varrho1: 5.263470995878728
    varrho2: 0.014821209752016569
    eps: 5.0
    lambda1: 0.1
    lambda2: 10.0
    lambda3: 3.0
    lambda4: 3.0
    gamma1: 0.0
    gamma2: 0.01
    gamma3: 0.01
    gamma4: 0.01
    theta_hat0: nominal
    beta_hat0: 0.04
    Theta_hat0: 0.4
    Upsilon_hat0: 0.05
    pinv_damping: 0.01
    command_limit: 1.1
    projection:
      enabled: true
      theta_rel_min: 0.5
      theta_rel_max: 1.5
      beta_max: 1.0
      Theta_abs_max: 1.0
      Upsilon_diag_min: 0.0
      Upsilon_diag_max: 0.2
      Upsilon_offdiag_abs_max: 0.02
    rbf:
      nodes: 7
      span: 1.0
      width: 1.0
reference:
  ros__parameters:
    type: paper
run:
  ros__parameters:
    mode: sampled
    duration: 15
    control_rate: 1000.0
    record_rate: 1000.0
    delay_periods: 1
