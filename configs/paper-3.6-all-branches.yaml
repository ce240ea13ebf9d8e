# Wittenburg (1968) §3.6: two homogeneous boxes 8:4:1 (m = 32) and 6:3:1 (m = 18), density 1,
# joined at the middles of their shortest edges.
# No `normal`: every branch (each box may lie on any of its sides) is enumerated.
name: paper-3.6-all-branches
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
    points: [[4, 2, 0], [-3, -1.5, 0]]
