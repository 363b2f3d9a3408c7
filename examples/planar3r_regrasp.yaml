name: planar3r_regrasp
description: >-
  A planar 3-R arm with a jaw gripper tosses a 20 cm bar and catches it again 5 cm along its
  axis, clear of its links, then brings arm and bar to rest; SKIP plans the toss (nhgen regrasp).
regrasp:
  arm:
    links:                                  # joint 1 at the origin, gravity along -y
      - {length: 0.40, mass: 2.0, com: 0.20, inertia: 0.030, viscous: 0.05}
      - {length: 0.35, mass: 1.5, com: 0.17, inertia: 0.020, viscous: 0.05}
      - {length: 0.15, mass: 0.5, com: 0.07, inertia: 0.002, viscous: 0.02}
    gravity: 9.81
  task:
    q0: [-1.2, 1.6, 0.6]                    # start pose [rad], at rest, bar grasped at xi = 0
    zeta: [0.0, 0.05, 0.0]                  # desired grasp offset at the catch (x, y [m], theta [rad])
    tau_max: [40.0, 25.0, 8.0]              # |tau_i| <= [N m]
    q_min: [-2.6, 0.15, -2.6]               # joint limits [rad]
    q_max: [2.6, 2.6, 2.6]
    qd_max: [8.0, 10.0, 15.0]               # |qdot_i| <= [rad/s]
    floor: -0.6                             # bar ends (and the hand while intercepting) above y = floor [m]
    tol_release: 0.02                       # |sin| of the angle between last link and release velocity
    tol_catch: 0.001                        # ||xi(t_g) - zeta||
    clearance: 0.005                        # object-link gap from release to catch [m]
    link_radius: 0.015                      # links are capsules of this radius [m]
    palm: 0.07                              # the last link ends this far behind the jaw centre [m]
    sep_margin: 0.1                         # object accelerates away from the palm at release [m/s^2]
    slip_max: 0.02                          # jaw contact points vs object material at the catch [m/s]
  object: {shape: bar, mass: 0.1, length: 0.2, radius: 0.01}   # [kg], [m]; bar, cylinder, box or sphere
  box:                                      # the sampling box Sigma of SKIP, one interval per sigma entry
    q1_r: [-1.0, 0.5]
    q2_r: [0.3, 2.2]
    q1_g: [-1.2, 0.5]
    q2_g: [0.3, 2.2]
    q3_g: [-2.0, 2.0]
    w1_4: [-3.0, 3.0]
    w1_5: [-3.0, 1.0]
    w2_4: [-3.0, 3.0]
    w2_5: [-3.0, 3.0]
    w3_4: [-3.0, 3.0]
    w3_5: [-3.0, 3.0]
    t_r: [0.4, 1.0]                         # release time [s]
    t_f: [0.25, 0.5]                        # flight time [s]
    t_s: [0.2, 0.5]                         # stop time: at rest at t_r + t_f + t_s [s]
  cost: time
