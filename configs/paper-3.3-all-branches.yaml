# Wittenburg (1968) §3.3: two homogeneous boxes 8:4:1 (m = 32) and 6:3:1 (m = 18), density 1,
# joined at the centres of their smallest faces.
# No `normal`: every branch (each box may lie on any of its sides) is enumerated.
name: paper-3.3-all-branches
bodies:
  - name: box1
    mass: 32.0
    shape: {box: [8, 4, 1]}
  - name: box2
    mass: 18.0
    shape: {box: [6, 3, 1]}
joints:
  - name: j1
    bodies: [box1, box2]
    points: [[4, 0, 0], [-3, 0, 0]]
