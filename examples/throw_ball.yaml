name: throw_ball
description: >-
  A planar 2-R arm swings underhand and throws a ball that rolls between two fingers of its hand
  until the pads' normal force reaches zero (after Senoo, Namiki and Ishikawa); the limits
  (end-effector speed <= 6 m/s, acceleration <= 58 m/s^2) and the target (a net of radius 10 cm
  at 3 m) are theirs. nhgen throw simulates it.
parameters:
  T_s: 0.6                 # swing time [s]
  th0: -2.288              # shoulder angle at t = 0 [rad] (from +x, counter-clockwise): aimed, README
  dth: 2.18                # shoulder swing [rad]
  e0: 0.6                  # elbow bend at t = 0, straightened by t = T_s [rad]
throw:
  arm:
    links: [0.55, 0.35]    # upper arm, forearm + hand [m]; the shoulder at the origin, y up
    joints:                # q_i(t) [rad]: a cycloidal shoulder swing, the elbow straightening with it
      - "th0 + dth*(t/T_s - sin(2*pi*t/T_s)/(2*pi))"
      - "e0*(1 - t/T_s + sin(2*pi*t/T_s)/(2*pi))"
    duration: 0.6          # [s]
  hand: {open: 0.33}       # the holding finger lets go at t = 0.33 s: the ball starts to roll
  ball: {mass: 0.05, radius: 0.03, start: 0.02}   # [kg], [m], y' of its centre on the fingers [m]
  fingers: {spacing: 0.02, length: 0.10}         # contact points 2 cm apart; fingers 10 cm long
  gravity: 9.81
  limits: {speed: 6.0, acceleration: 58.0}       # end effector [m/s], [m/s^2]
  target: {distance: 3.0, height: 0.0, radius: 0.1}   # the net's centre at (3, 0) m, radius 10 cm
  noise: {timing: 0.005, trials: 1000, seed: 0}  # the opening time's noise σ [s]
