# A 1-tonne bus with two solar arrays on drives and a zenith boom, as built (issue 20): the joints are
# fixed in both bodies (`built`), with springs unloaded at `rest`.  The mechanism has 3 + 1 + 1 + 2 = 7
# coordinates: the bus attitude, the two drive angles and the boom's two pin angles.
#
# Bus axes: e1 along-track-ish (flight direction at zero attitude), e2 the arrays' axis (±y), e3 the
# boom's side (zenith at zero attitude).  SI units; the orbit turns the springs (N·m/rad) into the
# dimensionless units of the gravity gradient (ω0² · kg·m²; here ω0 = 1.078e-3 rad/s).
#
# Scale of the springs: an array's moment about its own axis is ~13 kg·m², so the gravity-gradient
# torque stiffness is ~3 ω0² · 13 ≈ 5e-5 N·m/rad.  The drives here are deliberately soft (2e-5 N·m/rad:
# an unpowered drive held by its harness), so gravity and spring compete and the equilibria move away
# from `rest`; a powered drive (~10 N·m/rad) would simply sit at `rest`.
name: bus-two-arrays
bodies:
  - name: bus
    mass: 1000.0
    shape: {box: [1.8, 2.0, 2.2]}  # edges along e1, e2, e3 (m)
  - name: array_py  # +y wing: one panel 5 m x 2 m x 4 cm, long edge along its e1
    mass: 40.0
    shape: {box: [5.0, 2.0, 0.04]}
  - name: array_my  # -y wing, the same panel
    mass: 40.0
    shape: {box: [5.0, 2.0, 0.04]}
  - name: boom  # magnetometer / gravity-gradient boom: a 4 m tube, axis along its e1
    mass: 12.0
    shape: {cylinder: {radius: 0.03, length: 4.0}}
joints:
  - name: sada_py  # solar-array drive on the +y face; a 0.5 m yoke between the face and the panel
    bodies: [bus, array_py]
    points: [[0, 1.0, 0], [-3.0, 0, 0]]
    type: hinge
    axis: [0, 1, 0]  # bus axes: the drive turns the wing about its long axis
    # at angle 0 the panel's e1 (long edge) is the bus's +y, its e2 the bus's -x, its normal e3 the bus's +z
    built: [[0, -1, 0],
            [1, 0, 0],
            [0, 0, 1]]
    rest: 30.0  # degrees: the commanded sun angle where the drive's spring is unloaded
    stiffness: 2.0e-5  # N·m/rad
    damping: 1.0e-3  # N·m·s/rad
  - name: sada_my  # the same drive on the -y face, turning about the wing's own (outward) axis -y
    bodies: [bus, array_my]
    points: [[0, -1.0, 0], [-3.0, 0, 0]]
    type: hinge
    axis: [0, -1, 0]
    # at angle 0 the panel's e1 is the bus's -y, its e2 the bus's +x, its normal e3 the bus's +z
    built: [[0, 1, 0],
            [-1, 0, 0],
            [0, 0, 1]]
    rest: 30.0  # about -y: the two wings turn the same way about their own outward axes
    stiffness: 2.0e-5
    damping: 1.0e-3
  - name: boom_gimbal  # universal joint at the centre of the +z face; the tube's root 5 cm off its end
    bodies: [bus, boom]
    points: [[0, 0, 1.1], [-2.05, 0, 0]]
    type: universal
    # first pin fixed in the bus (its e1), second fixed in the boom (its e2); C maps the boom's e2 to
    # the bus's e2, perpendicular to the first pin, as a universal joint needs
    axes: [[1, 0, 0], [0, 1, 0]]
    # at angles 0 the boom's axis e1 points along the bus's +z, its e2 along +y, its e3 along -x
    built: [[0, 0, -1],
            [0, 1, 0],
            [1, 0, 0]]
    rest: [0.0, 0.0]
    stiffness: [2.0e-4, 2.0e-4]
    damping: [2.0e-3, 2.0e-3]
orbit:
  radius: 7.0e6  # m (about 620 km altitude), Earth's mu
