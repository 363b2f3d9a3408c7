name: chained_form
description: >-
  The chained-form system x1' = u1, x2' = u2, x3' = x2 u1, x4' = x3 u1 (Murray–Sastry):
  nilpotent of order 3, so Lafferriere–Sussmann steering is exact.
system:
  states: [x1, x2, x3, x4]
  inputs: [u1, u2]
  fields:
    u1: [1, 0, x2, x3]
    u2: [0, 1, 0, 0]
  domain: {x1: [-2, 2], x2: [-2, 2], x3: [-2, 2], x4: [-2, 2]}
lie: {depth: 4}
