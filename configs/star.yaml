# A branched (star) satellite: a hub with three arms hinged at the centres of three side faces.
# Every body's `normal` selects the branch with all e3 axes along the plane normal.
name: star
bodies:
  - {name: hub, mass: 60.0, shape: {box: [2.0, 1.6, 1.0]}, normal: [0, 0, 1]}
  - {name: arm1, mass: 6.0, shape: {box: [4.0, 0.6, 0.1]}, normal: [0, 0, 1]}
  - {name: arm2, mass: 6.0, shape: {box: [4.0, 0.6, 0.1]}, normal: [0, 0, 1]}
  - {name: arm3, mass: 9.0, shape: {box: [5.0, 0.8, 0.1]}, normal: [0, 0, 1]}
joints:
  - {bodies: [hub, arm1], points: [[1.0, 0, 0], [-2.0, 0, 0]]}
  - {bodies: [hub, arm2], points: [[-1.0, 0, 0], [-2.0, 0, 0]]}
  - {bodies: [hub, arm3], points: [[0, 0.8, 0], [-2.5, 0, 0]]}
