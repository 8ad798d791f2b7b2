# The paper's law tuned for the rsi_egm profile (UR10e as a stand-in, 250 Hz, four periods of
# delay: 16 ms), the V.1 task scaled to the arm (the derived circle): commands within its
# command limit, never shaped or stopped by the firmware, at 250 Hz and at half the rate
# (125 Hz, bounded there):
#   robot_vib_ctrl tune studies/tune_rsi_egm.yaml --out tuning/tune_rsi_egm   (60 trials)
# is tuning/tune_rsi_egm/best.yaml, copied here; checked on 100 seeds never used in tuning by
#   robot_vib_ctrl study studies/tuned_rsi_egm.yaml   (docs/study.md, 'Robot profiles')
# objective steady_max_err over train_seeds [0, 1, 2, 3, 4, 5]
sim_robot:
  ros__parameters:
    seed: 1
    physics_dt: 0.0005
    inner_loop:
      type: pi
      K_d:
      - 655.1267763868799
      - 991.971459896239
      - 272.0802548333424
      - 4.599215417891144
      - 0.8314073857020144
      - 0.034
      K_i:
      - 655.1267763868799
      - 991.971459896239
      - 272.0802548333424
      - 6.762791639081112
      - 1.7701826759281003
      - 0.034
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
      acceleration: 20.0
      policy: shape
      velocity:
      - 2.0943951023931953
      - 2.0943951023931953
      - 3.141592653589793
      - 3.141592653589793
      - 3.141592653589793
      - 3.141592653589793
    robot:
      urdf: ur10e
    stop:
      category: 1
      deceleration: 2.0
      standstill: 0.1
    timing:
      timeout: 0.1
      lost_limit: 10
    profile: rsi_egm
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
    varrho0: 1.7901185243490096
    varrho1: 13.85652026294345
    varrho2: 4.883442683042809
    eps: 11.810722776501303
    lambda1: 0.1
    lambda2: 10.0
    lambda3: 3.0
    lambda4: 0.08290168500073405
    gamma1: 0.0
    gamma2: 0.01
    gamma3: 0.01
    gamma4: 0.01
    beta_hat0: 0.04
    Theta_hat0: 0.4
    Upsilon_hat0: 0.02845353913102123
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
    command_limit: 1.0471975511965976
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
    - 0.5319199999712466
    - 0.17415000007718037
    - 0.6768499999642812
    radii:
    - 0.15948000000484866
    - 0.15948000000484866
    - 0.15948000000484866
    workspace_min:
    - -1.2223600000820887
    - -1.5801299999761549
    - -1.077430000089054
    workspace_max:
    - 2.2862000000245817
    - 1.9284300001305155
    - 2.4311300000176166
run:
  ros__parameters:
    mode: sampled
    duration: 15
    control_rate: 250.0
    record_rate: 1000.0
    delay_periods: 4
