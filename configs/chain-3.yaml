# Three boxes joined end to end at the centres of their smallest faces: a special-class chain.
name: chain-3
bodies:
  - {name: b1, mass: 32.0, shape: {box: [8, 4, 1]}}
  - {name: b2, mass: 18.0, shape: {box: [6, 3, 1]}}
  - {name: b3, mass: 8.0, shape: {box: [4, 2, 1]}}
joints:
  - {bodies: [b1, b2], points: [[4, 0, 0], [-3, 0, 0]]}
  - {bodies: [b2, b3], points: [[3, 0, 0], [-2, 0, 0]]}
