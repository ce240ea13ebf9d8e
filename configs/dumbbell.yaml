# A gravity-gradient boom: a bus, a 10 m boom and a tip mass, joined end to end on one line.
# The classic stabiliser: stable with the boom along the local vertical.
name: dumbbell
bodies:
  - name: bus
    mass: 200.0
    shape: {box: [1.0, 1.2, 0.8]}
  - name: boom
    mass: 4.0
    shape: {cylinder: {radius: 0.03, length: 10.0}}
  - name: tip
    mass: 10.0
    shape: {sphere: {radius: 0.15}}
joints:
  - {name: root, bodies: [bus, boom], points: [[0.5, 0, 0], [-5.0, 0, 0]]}
  - {name: end, bodies: [boom, tip], points: [[5.0, 0, 0], [-0.15, 0, 0]]}
orbit:
  period: 5800
