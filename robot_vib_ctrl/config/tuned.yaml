# The paper's Sec. V.1 robot and task with the controller gains found by tuning, for a real ROS
# loop: sampled at 1 kHz with one period of transport delay, the datasheet DH table in the
# controller, commands scaled to max|qd_ci| <= 1.1 rad/s (the paper's peak); tuned so that the
# same gains also track, with a clean command, at 500 Hz.
# Everything is the "ros" configuration (config/ros.yaml) except varrho0, varrho1, varrho2
# (trial 50 of `robot_vib_ctrl tune studies/tune_tuned.yaml`, which reproduces them) and
# command_limit.  Results over 100 held-out seeds: docs/study.md.
sim_robot:
  ros__parameters:
    seed: 1
    physics_dt: 0.0005            # 2 kHz physics step (2 steps per 1 kHz control period)
    initial_q: [0.6, 0.4, 0.2, 0.0, 0.0]
    gamma_model: paper            # the paper's explicit Gamma (31)-(32); 'physical' = -sum m J_c^T
    robot:
      joints: [joint1, joint2, joint3, joint4, joint5]
      d: [0.35, 0.0, 0.0, 0.0, 0.15]
      a: [0.016, 0.22, 0.22, 0.0, 0.0]
      alpha: [1.5707963267948966, 0.0, 0.0, 1.5707963267948966, 0.0]
      mass: [2.0, 3.0, 3.0, 1.7, 0.8]
      # choice: each centre of mass at the middle of its DH segment, in DH frame i [m]
      com: [-0.008, -0.175, 0.0,   -0.11, 0.0, 0.0,   -0.11, 0.0, 0.0,   0.0, 0.0, 0.0,   0.0, 0.0, -0.075]
      # Ixx, Iyy, Izz, Ixy, Ixz, Iyz per link, about the COM, axes of DH frame i [kg m^2]
      inertia: [0.8e-3, 1.6e-3, 1.9e-3, 0.6e-3, 0.0, 0.0,
                799.9e-6, 1.7e-3, 1.7e-3, 0.0, 0.0, 0.0,
                0.8e-3, 12.5e-3, 12.5e-3, 0.0, 0.0, 0.0,
                0.6e-3, 0.6e-3, 0.3e-3, 0.0, 0.0, 0.0,
                0.9e-3, 0.9e-3, 0.2e-3, 0.0, 0.0, 0.0]
    inner_loop:                   # hidden PI velocity loop (30)
      type: pi
      K_d: 10.0
      K_i: 10.0
    vibration:                    # (33) with Simulink band-limited white noise
      enabled: true
      b: [0.5, 0.5, 0.5]
      power: [2.0, 2.0, 2.0]
      t_c: 0.05
    tracker:
      noise_std: 0.0
    limits:                       # the robot's command limits (public, like a datasheet; ROS layer)
      velocity: 3.14              # rad/s per joint
      acceleration: 2000.0        # rad/s^2 of the command stream; the controller's first command
                                  # steps 0 -> 1.5 rad/s in 1 ms, so lower values reshape it
      policy: shape               # shape: scale down (UR-like); strict: reject + fault (Franka-like)
controller:
  ros__parameters:
    type: adaptive_nn
    robot:                        # what the user knows: the datasheet's DH table
      joints: [joint1, joint2, joint3, joint4, joint5]
      d: [0.35, 0.0, 0.0, 0.0, 0.15]
      a: [0.016, 0.22, 0.22, 0.0, 0.0]
      alpha: [1.5707963267948966, 0.0, 0.0, 1.5707963267948966, 0.0]
    locked_joints: [joint5]       # choice: qd_c5 = 0 by zeroing the joint-5 row of (19)
    gamma_model: paper            # structure of Q(q, z): (31)-(32), Theta in R^28
    varpi: 0.001
    varrho0: 35.68230605918556    # tuned (studies/tune_tuned.yaml)
    varrho1: 5.263470995878728    # tuned
    varrho2: 0.014821209752016569 # tuned
    eps: 5.0
    lambda1: 0.1                  # slow kinematic adaptation: theta_hat(0) is the datasheet's
    lambda2: 10.0
    lambda3: 3.0                  # choice: not given in the paper; = lambda1 = lambda4
    lambda4: 3.0
    gamma1: 0.0                   # no leakage towards 0: projection bounds theta_hat instead
    gamma2: 0.01
    gamma3: 0.01
    gamma4: 0.01
    theta_hat0: nominal           # datasheet lengths, as a real user has them
    beta_hat0: 0.04
    Theta_hat0: 0.4
    Upsilon_hat0: 0.05            # realistic K_d^-1 guess; bounds the direct gain (docs/model.md)
    pinv_damping: 0.01            # damped least squares near singularities
    command_limit: 1.1            # not in the paper: scale qd_c so that max |qd_ci| <= 1.1 rad/s
                                  # (acts in the first ~1 s of the 0.1 m initial error only)
    projection:                   # box projection of the estimates after each step
      enabled: true
      theta_rel_min: 0.5          # theta_hat within [0.5, 1.5] x nominal
      theta_rel_max: 1.5
      beta_max: 1.0
      Theta_abs_max: 1.0
      Upsilon_diag_min: 0.0
      Upsilon_diag_max: 0.2
      Upsilon_offdiag_abs_max: 0.02
    rbf:                          # choice: 7 centres c*1 on the diagonal of [q, qd_r], c in [-1, 1]
      nodes: 7
      span: 1.0
      width: 1.0
reference:
  ros__parameters:
    type: paper                   # (29)
run:
  ros__parameters:
    mode: sampled
    duration: 25.0
    control_rate: 1000.0
    record_rate: 1000.0
    delay_periods: 1
