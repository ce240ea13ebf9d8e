# A single body with principal moments 1.0, 0.8, 0.9: one attitude class lies in the DeBra–Delp
# region (gyroscopically stable only), one in the Lagrange region.
name: single-debra-delp
bodies:
  - name: body
    mass: 1.0
    inertia: [1.0, 0.8, 0.9]
orbit:
  period: 5400
