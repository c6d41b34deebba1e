description: a single upright box in the middle of the table
support_plane_z: 0.0
objects:
  - {name: box, shape: box, x: 0.0, y: 0.0, yaw: 0.35, size: [0.025, 0.035, 0.03]}
