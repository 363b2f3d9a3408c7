name: ellipsoid_on_plane
description: An ellipsoid rolling on a flat finger; its latitude chart is not orthogonal, so the general forms apply.
parameters: {a: 1.0, b: 0.8, c: 0.6}
object:
  surface: ellipsoid
  semi_axes: [a, b, c]
fingers:
  - {name: f, surface: plane, contact: soft_finger}
inputs: finger_relative_to_object
