# The paper's law tuned for the ur_e profile (UR5e, 500 Hz, one period of delay), the V.1 task
# scaled to the arm (the derived circle): commands within its command limit (1.57 rad/s), never
# shaped or stopped by the firmware, at 500 Hz and at half the rate (250 Hz):
#   robot_vib_ctrl tune studies/tune_ur_e.yaml --out tuning/tune_ur_e   (60 trials, ~30 min)
# is tuning/tune_ur_e/best.yaml, copied here; checked on 100 seeds never used in tuning by
#   robot_vib_ctrl study studies/tuned_ur_e.yaml   (docs/study.md, 'Robot profiles')
# objective steady_max_err over train_seeds [0, 1, 2, 3, 4, 5]
sim_robot:
  ros__parameters:
    seed: 1
    physics_dt: 0.0005
    inner_loop:
      type: pi
      K_d:
      - 217.50863445451873
      - 345.8762346327718
      - 88.75534706442664
      - 2.3239212533367035
      - 0.5351525698588466
      - 0.025756
      K_i:
      - 217.50863445451873
      - 345.8762346327718
      - 88.75534706442664
      - 3.8039330635675217
      - 1.1081630511139418
      - 0.025756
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
      acceleration: 40.0
      policy: shape
      velocity:
      - 3.141592653589793
      - 3.141592653589793
      - 3.141592653589793
      - 3.141592653589793
      - 3.141592653589793
      - 3.141592653589793
    robot:
      urdf: ur5e
    stop:
      category: 1
      deceleration: 4.0
      standstill: 0.1
    timing:
      timeout: 0.04
    profile: ur_e
    initial_q:
    - 0.0
    - -1.5707963267948966
    - 1.5707963267948966
    - -1.5707963267948966
    - -1.5707963267948966
    - 0.0
controller:
  ros__parameters:
    type: adaptive_nn
    varpi: 0.001
    varrho0: 74.46897843222126
    varrho1: 0.9641913095950487
    varrho2: 3.834729481100874
    eps: 0.2112283229165153
    lambda1: 0.1
    lambda2: 10.0
    lambda3: 3.0
    lambda4: 16.944988140003055
    gamma1: 0.0
    gamma2: 0.01
    gamma3: 0.01
    gamma4: 0.01
    beta_hat0: 0.04
    Theta_hat0: 0.4
    Upsilon_hat0: 0.1501289237048944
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
    command_limit: 1.5707963267948966
reference:
  ros__parameters:
    type: paper
    home:
    - 0.0
    - -1.5707963267948966
    - 1.5707963267948966
    - -1.5707963267948966
    - -1.5707963267948966
    - 0.0
    centre:
    - 0.376919999975484
    - 0.1333000000462918
    - 0.48789999997265976
    radii:
    - 0.11498000000408769
    - 0.11498000000408769
    - 0.11498000000408769
    workspace_min:
    - -0.8878600000694805
    - -1.1314799999986727
    - -0.7768800000723047
    workspace_max:
    - 1.6417000000204485
    - 1.3980800000912563
    - 1.7526800000176244
run:
  ros__parameters:
    mode: sampled
    duration: 15
    control_rate: 500.0
    record_rate: 1000.0
    delay_periods: 1
