# A bus with two solar arrays on sprung drives (hinges about the bus's e2 axis, preloaded) and a boom
# on a universal joint, every joint as built (issue 20; docs/config.md "As built").
name: bus-arrays-as-built
orbit: {period: 5400}
bodies:
  - {name: bus, mass: 1200, shape: {box: [1.8, 2.0, 1.6]}}
  - {name: north, mass: 60, shape: {box: [0.05, 4.0, 1.6]}}
  - {name: south, mass: 60, shape: {box: [0.05, 4.0, 1.6]}}
  - {name: boom, mass: 15, shape: {cylinder: {radius: 0.04, length: 3.0}}}
joints:
  - name: sada-n
    bodies: [bus, north]
    points: [[0.0, 1.0, 0.0], [0.0, -2.0, 0.0]]
    type: hinge
    axis: [0, 1, 0]
    built: [[1, 0, 0], [0, 1, 0], [0, 0, 1]]
    stiffness: 2.0e-4
    rest: 20
  - name: sada-s
    bodies: [bus, south]
    points: [[0.0, -1.0, 0.0], [0.0, 2.0, 0.0]]
    type: hinge
    axis: [0, 1, 0]
    built: [[1, 0, 0], [0, 1, 0], [0, 0, 1]]
    stiffness: 2.0e-4
    rest: -20
  - name: gimbal
    bodies: [bus, boom]
    points: [[0.0, 0.0, 0.8], [-1.5, 0.0, 0.0]]
    type: universal
    axes: [[1, 0, 0], [0, 1, 0]]
    built: {axis: [0, 1, 0], angle: -90}
    stiffness: [1.0e-3, 1.0e-3]
