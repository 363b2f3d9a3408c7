name: torus_on_plane
description: A torus rolling on a flat finger (on its outer, convex part the curvature sum is regular).
parameters: {R: 1.0, r: 0.3}
object: {surface: torus, major_radius: R, minor_radius: r}
fingers:
  - {name: f, surface: plane, contact: soft_finger}
inputs: finger_relative_to_object
lie: {depth: 3}
