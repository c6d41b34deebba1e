description: three objects well apart - a box, an upright cylinder and an ellipsoid
support_plane_z: 0.0
objects:
  - {name: box, shape: box, x: -0.08, y: -0.07, yaw: 0.5, size: [0.02, 0.03, 0.025]}
  - {name: can, shape: cylinder, x: 0.07, y: -0.05, yaw: 0.0, size: [0.025, 0.025, 0.04]}
  - {name: egg, shape: ellipsoid, x: 0.0, y: 0.08, yaw: -0.4, size: [0.02, 0.03, 0.02]}
