# A bus with two solar panels on hinges (torsional springs and dampers about the hinge axes) and a
# universal-jointed antenna boom.  Equilibria do not depend on the joint types; `nbody-eq stability`
# analyses each one with these mechanisms.
name: hinged-panels
bodies:
  - {name: bus, mass: 300.0, shape: {box: [1.6, 1.4, 1.2]}, normal: [0, 0, 1]}
  - {name: panel1, mass: 20.0, shape: {box: [3.0, 1.0, 0.04]}, normal: [0, 0, 1]}
  - {name: panel2, mass: 20.0, shape: {box: [3.0, 1.0, 0.04]}, normal: [0, 0, 1]}
joints:
  - name: hinge1
    bodies: [bus, panel1]
    points: [[0.8, 0, 0], [-1.5, 0, 0]]
    type: hinge
    axis: [0, 0, 1]
    stiffness: 0.05
    damping: 0.5
  - name: hinge2
    bodies: [bus, panel2]
    points: [[-0.8, 0, 0], [1.5, 0, 0]]
    type: universal
    axes: [[0, 0, 1], [0, 1, 0]]
    stiffness: [0.05, 0.02]
    damping: [0.5, 0.2]
orbit:
  radius: 7.0e6
