name: four_fingers_sphere
description: >-
  A ball of radius r_o held by four spherical fingertips of radius 1.375 in (Goodwine n.d.-a, §4),
  soft-finger contacts; at least three fingers stay in contact while one is lifted and moved.
parameters: {r_o: 4.0, r_f: 1.375, mu: 0.8, gamma: 0.2}
grasp:
  object: {surface: sphere, radius: r_o}
  fingers:
    - {name: a, surface: sphere, radius: r_f, contact: soft_finger}
    - {name: b, surface: sphere, radius: r_f, contact: soft_finger}
    - {name: c, surface: sphere, radius: r_f, contact: soft_finger}
    - {name: d, surface: sphere, radius: r_f, contact: soft_finger}
  friction: mu
  torsion: gamma
  min_contacts: 3
  station_angle: 30   # degrees: the gait planner's stations from ±axis
  lift_height: 0.1    # a lifted finger's gap
  segment_angle: 3    # degrees: the most the object turns per planning segment
