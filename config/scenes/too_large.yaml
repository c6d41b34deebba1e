description: a crate too large for the hand in every direction, and a small box beside it
support_plane_z: 0.0
objects:
  - {name: crate, shape: box, x: -0.04, y: 0.0, yaw: 0.0, size: [0.08, 0.09, 0.04]}
  - {name: small, shape: box, x: 0.10, y: 0.06, yaw: 0.3, size: [0.018, 0.025, 0.02]}
