# A bus with one solar panel on a hinge about the bus's e1 axis, built flat (C = E), a preloaded spring.
name: bus-panel-hinge
bodies:
  - {name: bus, mass: 1000, shape: {box: [2.0, 1.6, 1.2]}}
  - {name: panel, mass: 60, shape: {box: [4.0, 0.05, 1.5]}}
joints:
  - name: sada
    bodies: [bus, panel]
    points: [[1.0, 0.0, 0.0], [-2.1, 0.0, 0.0]]
    type: hinge
    axis: [1, 0, 0]
    built: [[1, 0, 0], [0, 1, 0], [0, 0, 1]]
