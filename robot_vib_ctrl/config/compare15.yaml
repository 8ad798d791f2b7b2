# Baseline [15] (Wang et al., dynamic modularity; the paper's Sec. V.2 comparison) in the
# 'ros' scenario: sim_robot, reference and run are copied verbatim from ros.yaml (same robot,
# hidden PI loop (30), vibration and seed; sampled at 1 kHz with one period of delay).
# The controller is a reconstruction of [15]'s task-space outer loop for a PI inner loop:
# equations (B1)-(B8) and every assumption in docs/model.md, "Baseline [15]".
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
    type: wang_observer
    robot:                        # what the user knows: the datasheet's DH table
      joints: [joint1, joint2, joint3, joint4, joint5]
      d: [0.35, 0.0, 0.0, 0.0, 0.15]
      a: [0.016, 0.22, 0.22, 0.0, 0.0]
      alpha: [1.5707963267948966, 0.0, 0.0, 1.5707963267948966, 0.0]
    locked_joints: [joint5]       # as for the paper's controller: qd_c5 = 0 (Sec. V)
    # --- the paper's values for [15] (Sec. V.2) ---
    gamma: [5.0, 5.0, 10.0]       # task-space gain of (B1)
    Gamma_d: 1.0                  # I: adaptation gain of a_hat_d (B7); 55 here, 54 in the paper
    Lambda: 0.01                  # 0.01 I_5: scaling of the dynamic compensation in (B6)
    Lambda_I: 0.2                 # 0.2 I_5: adaptation gain of w_hat_I (B8)
    a_hat_d0: 0.0                 # a_hat_d(0) = 0
    w_hat_I0: 2.0                 # w_hat_I(0) = 2 x 1_5 (true K_P^-1 K_I = 1)
    # --- not in the paper (choices, docs/model.md) ---
    bias: true                    # constant-torque columns: the hidden integrator's preload
    w_hat_I_min: 0.01             # projection: W_hat_I > 0 keeps (B5) stable
    w_hat_I_max: 100.0
    pinv_damping: 0.0             # undamped J^+ (the paper gives no damping for [15])
    command_limit: 0.0            # none; the peak (4.4 rad/s at t=0) exceeds limits.velocity:
                                  # over ROS consider 3.0 (offline effect: none after 2 s)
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
