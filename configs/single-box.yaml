# A single homogeneous box 3 x 2 x 1 m of 100 kg: 24 equilibrium attitudes in 6 classes.
name: single-box
bodies:
  - name: bus
    mass: 100.0
    shape: {box: [3, 2, 1]}
