name: push_block
description: >-
  A planar 2-R arm moves a square block across the floor by friction, pressing on its top
  face (Robotics 2010, chapter A, §5): the hand sticks to the block while the block slides
  (dragging), or slides over the block while the block sticks (repositioning); nhgen
  simulate time-steps the frictional LCP of eqs. (49)-(52).
contact_dynamics:
  dt: 0.02                                  # one cycle of simulation and control [s]
  gravity: 9.81
  arm:
    links:                                  # joint 1 at the origin; uniform 1 m, 1 kg rods
      - {length: 1.0, mass: 1.0, com: 0.5, inertia: 1/12}
      - {length: 1.0, mass: 1.0, com: 0.5, inertia: 1/12}
    q_min: [0, null]                        # q1 in [0, 1.6] rad, no limit on q2
    q_max: [1.6, null]
    tau_min: [-5, -20]                      # [N m]
    tau_max: [20, 5]
  body:
    shape: box                              # the square block, side a = 0.336 m
    width: 0.336
    height: 0.336
    mass: 1.0                               # not readable in the seed; chosen
  contacts:
    - {name: hand_block, kind: hand_on_face, face: top, mu: 0.6}    # point 1
    - {name: block_floor, kind: body_on_ground, mu: 0.2}            # point 2, the floor y = 0
  task:
    arm: [pi/3, -pi/2, 0, 0]                # q1, q2, qd1, qd2 at the start
    body: [1.440, 0.168, 0, 0]              # x_o, y_o (on the floor), xd_o, yd_o
    contact: hand_block
    l: 0.1090                               # the hand's start along the top face [m]
    goal: [0.620, 0.3362]                   # (x, l)
    press: [10.0, 1.0]                      # desired normal force dragging / sliding [N]
    speed: 0.2                              # hand speed [m/s]
    kp: 400.0
    kd: 40.0
    max_steps: 1500
