# A 300 t station pair in SI units (kg, m), as engineers write it (issue 11): two 150 t modules, each
# 110 m long, joined end to end at docking ports 2 m and 1.2 m off their long (principal) axes.
# Before the fix this file gave 176 classes plus 16 bogus "singular endpoint" continua, complete,
# where the same pair in units of 100 t gives 192.
name: station-pair-si
bodies:
  - name: core
    mass: 150000.0
    shape: {box: [110.0, 10.0, 8.0]}
  - name: lab
    mass: 150000.0
    shape: {box: [110.0, 8.0, 6.0]}
joints:
  - name: port
    bodies: [core, lab]
    points: [[55.0, 2.0, 0.0], [-55.0, 1.2, 0.0]]
