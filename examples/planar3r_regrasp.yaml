name: planar3r_regrasp
description: >-
  A planar 3-R arm with a jaw gripper tosses a 20 cm bar, flips it (zeta_th = pi) and catches
  it again 5 cm along its axis; SKIP plans the toss (nhgen regrasp).
regrasp:
  arm:
    links:                                  # joint 1 at the origin, gravity along -y
      - {length: 0.40, mass: 2.0, com: 0.20, inertia: 0.030, viscous: 0.05}
      - {length: 0.35, mass: 1.5, com: 0.17, inertia: 0.020, viscous: 0.05}
      - {length: 0.15, mass: 0.5, com: 0.07, inertia: 0.002, viscous: 0.02}
    gravity: 9.81
  task:
    q0: [-1.2, 1.6, 0.6]                    # start pose [rad], at rest, bar grasped at xi = 0
    zeta: [0.0, 0.05, pi]                   # desired grasp offset at the catch (x, y [m], theta [rad])
    tau_max: [40.0, 25.0, 8.0]              # |tau_i| <= [N m]
    q_min: [-2.6, 0.15, -2.6]               # joint limits [rad]
    q_max: [2.6, 2.6, 2.6]
    qd_max: [8.0, 10.0, 15.0]               # |qdot_i| <= [rad/s]
    floor: -0.6                             # bar ends (and the hand while intercepting) above y = floor [m]
    tol_release: 0.02                       # |sin| of the angle between last link and release velocity
    tol_catch: 0.001                        # ||xi(t_g) - zeta||
    bar_mass: 0.1                           # [kg]
    bar_length: 0.2                         # [m]
  box:                                      # the sampling box Sigma of SKIP, one interval per sigma entry
    q1_r: [-1.5, 0.5]
    q2_r: [0.3, 2.2]
    q1_g: [-1.5, 0.5]
    q2_g: [0.3, 2.2]
    q3_g: [-2.0, 2.0]
    w1_4: [-3.0, 3.0]
    w1_5: [-3.0, 3.0]
    w2_4: [-3.0, 3.0]
    w2_5: [-3.0, 3.0]
    w3_4: [-3.0, 3.0]
    w3_5: [-3.0, 3.0]
    t_r: [0.4, 1.0]                         # release time [s]
    t_f: [0.25, 0.6]                        # flight time [s]
  cost: time
