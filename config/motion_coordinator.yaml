# Parameters of the motion_coordinator node. Motion coordinator: executes one grasp at a time on the hand arm, watches the tactile sensors and backs off on any anomaly.
motion_coordinator:
  ros__parameters:
    # Cartesian speed near objects, m/s.
    approach_speed: 0.05
    # Cartesian speed in free space, m/s.
    transport_speed: 0.15
    # Outer-finger force that counts as an unexpected contact, newtons.
    contact_threshold: 0.5
    # Drop-off position [x, y, z] in the world frame, metres.
    drop_off: [0.0, -0.45, 0.25]
