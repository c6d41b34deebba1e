description: a square block boxed in by two crates too large for the hand, touching its +x and +y sides (no closing direction, axial or turned, clears both); the corner between the crates' ends is open for the closed hand to push a crate away
support_plane_z: 0.0
objects:
  - {name: block, shape: box, x: 0.0, y: 0.0, yaw: 0.0, size: [0.02, 0.02, 0.025]}
  - {name: crate_x, shape: box, x: 0.0905, y: -0.065, yaw: 0.0, size: [0.07, 0.07, 0.03]}
  - {name: crate_y, shape: box, x: -0.065, y: 0.0905, yaw: 0.0, size: [0.07, 0.07, 0.03]}
