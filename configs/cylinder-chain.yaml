# A cylinder between two boxes: an axisymmetric body in a chain (its transverse axes are equivalent).
name: cylinder-chain
bodies:
  - {name: bus, mass: 50.0, shape: {box: [2.0, 1.5, 1.0]}}
  - {name: tank, mass: 20.0, shape: {cylinder: {radius: 0.4, length: 3.0}}}
  - {name: panel, mass: 8.0, shape: {box: [4.0, 1.0, 0.05]}}
joints:
  - {bodies: [bus, tank], points: [[1.0, 0, 0], [-1.5, 0, 0]]}
  - {bodies: [tank, panel], points: [[1.5, 0, 0], [-2.0, 0, 0]]}
