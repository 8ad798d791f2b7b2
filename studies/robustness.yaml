# config/tuned.yaml, unchanged (no retuning), against what its user does not know: the three
# hidden loops and a fourth with joint friction, true link lengths off the datasheet by
# +-10 % (the controller keeps the datasheet), twice the vibration power, the physical Gamma
# in the plant, +0.5 kg on link 5; 20 seeds each, never used in tuning.
#   robot_vib_ctrl study studies/robustness.yaml     -> studies/robustness/
scenario: tuned
seeds: {start: 100, stop: 120}
cases:
  - {name: nominal (pi)}
  - {name: pid_gravity, sim_robot.inner_loop.type: pid_gravity}
  - name: pi full K_d, tau_max
    sim_robot.inner_loop.K_d: [14,1,0,0,0, 1,12,1,0,0, 0,1,10,0,0, 0,0,0,9,0, 0,0,0,0,8]
    sim_robot.inner_loop.K_i: 6.0
    sim_robot.inner_loop.tau_max: 25.0
  - name: pi + joint friction
    sim_robot.friction.viscous: [2.0, 2.0, 1.0, 0.2, 0.2]
    sim_robot.friction.coulomb: [1.5, 1.5, 1.0, 0.2, 0.2]
  - name: links +10 %
    sim_robot.robot.a: [0.0176, 0.242, 0.242, 0.0, 0.0]
    sim_robot.robot.d: [0.385, 0.0, 0.0, 0.0, 0.165]
  - name: links -10 %
    sim_robot.robot.a: [0.0144, 0.198, 0.198, 0.0, 0.0]
    sim_robot.robot.d: [0.315, 0.0, 0.0, 0.0, 0.135]
  - {name: vibration power x2, sim_robot.vibration.power: [4.0, 4.0, 4.0]}
  - {name: physical Gamma in the plant, sim_robot.gamma_model: physical}
  - {name: payload +0.5 kg on link 5, sim_robot.robot.mass: [2.0, 3.0, 3.0, 1.7, 1.3]}
