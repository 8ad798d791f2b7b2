# The paper's law tuned for the franka profile (Panda, 1 kHz, one period of delay, strict
# velocity/acceleration/jerk limits, its rate limiter on as libfranka's limitRate), the V.1
# task scaled to the arm (the derived circle): commands within its command limit, no reflex,
# the rate limiter acting only on the first steps, at 1 kHz and at half the rate (500 Hz):
#   robot_vib_ctrl tune studies/tune_franka.yaml --out tuning/tune_franka   (60 trials)
# is tuning/tune_franka/best.yaml, copied here; checked on 100 seeds never used in tuning by
#   robot_vib_ctrl study studies/tuned_franka.yaml   (docs/study.md, 'Robot profiles')
# objective steady_max_err over train_seeds [0, 1, 2, 3, 4, 5]
sim_robot:
  ros__parameters:
    seed: 1
    physics_dt: 0.0005
    inner_loop:
      type: pi
      K_d:
      - 88.14235325231981
      - 219.39267977628393
      - 138.2161844349673
      - 101.82318546782192
      - 5.434429887652771
      - 5.4809702948349335
      - 0.6684151967360946
      K_i:
      - 88.14235325231981
      - 219.39267977628393
      - 138.2161844349673
      - 101.82318546782192
      - 5.434429887652771
      - 5.658287185350552
      - 0.6684151967360946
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
      acceleration:
      - 15.0
      - 7.5
      - 10.0
      - 12.5
      - 15.0
      - 20.0
      - 20.0
      policy: strict
      velocity:
      - 2.175
      - 2.175
      - 2.175
      - 2.175
      - 2.61
      - 2.61
      - 2.61
      jerk:
      - 7500.0
      - 3750.0
      - 5000.0
      - 6250.0
      - 7500.0
      - 10000.0
      - 10000.0
      rate_limiter: true
      fault_names: franka
    robot:
      urdf: panda
    stop:
      category: 0
    timing:
      lost_limit: 20
    profile: franka
    initial_q:
    - 0.0
    - -0.7853981633974483
    - 0.0
    - -2.356194490192345
    - 0.0
    - 1.5707963267948966
    - 0.7853981633974483
controller:
  ros__parameters:
    type: adaptive_nn
    varpi: 0.001
    varrho0: 44.10134401203018
    varrho1: 3.117773774489708
    varrho2: 6.424989881062654
    eps: 0.12134495788075493
    lambda1: 0.1
    lambda2: 10.0
    lambda3: 3.0
    lambda4: 20.344786579779438
    gamma1: 0.0
    gamma2: 0.01
    gamma3: 0.01
    gamma4: 0.01
    beta_hat0: 0.04
    Theta_hat0: 0.4
    Upsilon_hat0: 0.005710389346314925
    pinv_damping: 0.01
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
    gamma_model: physical
    command_limit: 1.0875
reference:
  ros__parameters:
    type: paper
    home:
    - 0.0
    - -0.7853981633974483
    - 0.0
    - -2.356194490192345
    - 0.0
    - 1.5707963267948966
    - 0.7853981633974483
    centre:
    - 0.20089056659294116
    - -2.3679704553216237e-16
    - 0.5902820523028393
    radii:
    - 0.10600000000000001
    - 0.10600000000000001
    - 0.10600000000000001
    workspace_min:
    - -0.965109433407059
    - -1.1660000000000004
    - -0.5757179476971609
    workspace_max:
    - 1.3668905665929414
    - 1.166
    - 1.7562820523028395
run:
  ros__parameters:
    mode: sampled
    duration: 15
    control_rate: 1000.0
    record_rate: 1000.0
    delay_periods: 1
