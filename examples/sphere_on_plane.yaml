name: sphere_on_plane
description: A ball rolling on a flat finger (the plate-ball system).
parameters: {r_o: 1.0}
object: {surface: sphere, radius: r_o}
fingers:
  - {name: f, surface: plane, contact: soft_finger}
inputs: finger_relative_to_object
lie: {depth: 3}
