name: puma560_regrasp
description: >-
  A PUMA 560 (Corke & Armstrong-Helouvry 1994 parameters) holding a 20 cm bar along its approach
  axis tosses it up, catches it again 4 cm further along its axis, clear of its links and hand,
  then brings arm and bar to rest; SKIP plans the toss (nhgen regrasp).
regrasp:
  arm: {preset: puma560, gravity: 9.81}     # 6 axes, spherical wrist, gravity along -z
  task:
    q0: [0.0, -0.4, -0.6, 0.0, 1.0, 0.0]    # start pose [rad], at rest: wrist centre (0.77, -0.15, 0.72) m, hand up
    hold: 0.2                               # bar centre ahead of the wrist centre along the approach axis [m]
    shift: 0.04                             # grasp moved along the bar's axis at the catch [m]
    tau_max: [97.6, 186.4, 89.4, 24.2, 20.1, 21.3]   # |tau_i| <= [N m] (illustrative limits)
    q_min: [-2.79, -0.78, -3.92, -1.91, -1.74, -4.64]  # joint limits [rad]
    q_max: [2.79, 3.92, 0.78, 2.96, 1.74, 4.64]
    qd_max: [8.0, 8.0, 8.0, 10.0, 10.0, 10.0]          # |qdot_i| <= [rad/s] (illustrative limits)
    floor: 0.3                              # bar ends and wrist centre above z = floor [m]
    tol_release: 0.02                       # |sin| of the angle between approach axis and release velocity
    tol_catch: 0.001                        # norm of the relative state at the catch
    clearance: 0.005                        # bar-link gap from release to catch [m]
    link_radius: 0.03                       # links and hand are capsules of this radius [m]
    palm: 0.05                              # the hand's capsule: wrist centre to palm along the approach axis [m]
    bar_points: 5                           # bar sampled every L/5 (each point of it within L/10 of a sample)
    sep_margin: 0.1                         # bar accelerates away from the palm at release [m/s^2]
    slip_max: 0.02                          # jaw contacts vs bar at the catch [m/s]
    wrist_margin: 0.1                       # sin(q5) >= this at release and catch
  object: {shape: bar, mass: 0.1, length: 0.2, radius: 0.01}   # [kg], [m]; bar or cylinder
  box:                                      # the sampling box Sigma of SKIP; a number fixes the entry
    q1_r: [-0.3, 0.3]
    q2_r: [-0.5, -0.1]
    q3_r: [-0.9, -0.4]
    q6_r: [-0.5, 0.5]
    q1_g: [-0.3, 0.3]
    q2_g: [-0.5, -0.1]
    q3_g: [-0.9, -0.4]
    w1_4: 0.0
    w1_5: 0.0
    w2_4: [-2.0, 2.0]
    w2_5: [-2.0, 0.5]
    w3_4: [-2.0, 2.0]
    w3_5: [-2.0, 0.5]
    w4_4: 0.0
    w4_5: 0.0
    w5_4: 0.0
    w5_5: 0.0
    w6_4: 0.0
    w6_5: 0.0
    t_r: [0.35, 0.65]                       # release time [s]
    t_f: [0.3, 0.42]                        # flight time [s]
    t_s: [0.2, 0.35]                        # stop time: at rest at t_r + t_f + t_s [s]
  cost: time
