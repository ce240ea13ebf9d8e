# A single body with principal moments 2, 3, 1: its stable class has the largest moment about the
# orbit normal x2 and the smallest about the local vertical x3 (Lagrange region).
name: single-lagrange
bodies:
  - {name: body, mass: 10.0, inertia: [2.0, 3.0, 1.0]}
