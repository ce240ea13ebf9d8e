# A bus and an instrument boom joined by a ball joint whose points lie off every principal plane of
# either body: a generic design. It has no planar or collinear equilibria at all; every equilibrium
# attitude is fully three-dimensional (the spatial family).
name: generic-pair
bodies:
  - name: bus
    mass: 1200.0                       # kg
    inertia: [[950.0, 40.0, -25.0], [40.0, 1310.0, 60.0], [-25.0, 60.0, 1620.0]]   # kg m^2, about the CM
  - name: boom
    mass: 150.0
    inertia: [[420.0, -30.0, 12.0], [-30.0, 95.0, 18.0], [12.0, 18.0, 450.0]]
joints:
  - name: hinge-point
    bodies: [bus, boom]
    points: [[0.9, 0.45, 0.7], [-1.6, 0.3, -0.25]]   # m, from each body's CM in its own axes
orbit:
  period: 5800                         # s
