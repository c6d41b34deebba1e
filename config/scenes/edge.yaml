description: objects across the default region's edge (0.30 m square), a 10 mm cube and a crate too large for the hand half outside the region
support_plane_z: 0.0
objects:
  - {name: can_at_edge, shape: cylinder, x: 0.15, y: 0.05, yaw: 0.0, size: [0.02, 0.02, 0.04]}
  - {name: box_at_edge, shape: box, x: -0.03, y: -0.155, yaw: 0.0, size: [0.02, 0.03, 0.02]}
  - {name: crate_at_edge, shape: box, x: -0.17, y: 0.06, yaw: 0.0, size: [0.08, 0.09, 0.04]}
  - {name: tiny_cube, shape: box, x: 0.02, y: 0.02, yaw: 0.0, size: [0.005, 0.005, 0.005]}
