description: a tight cluster of twelve objects of mixed heights and shapes
support_plane_z: 0.0
objects:
  - {name: c01, shape: box, x: -0.10, y: -0.10, yaw: 0.1, size: [0.018, 0.022, 0.030]}
  - {name: c02, shape: cylinder, x: -0.03, y: -0.11, yaw: 0.0, size: [0.02, 0.02, 0.05]}
  - {name: c03, shape: box, x: 0.05, y: -0.10, yaw: -0.3, size: [0.02, 0.025, 0.015]}
  - {name: c04, shape: rounded_block, x: 0.125, y: -0.095, yaw: 0.6, size: [0.018, 0.024, 0.025]}
  - {name: c05, shape: ellipsoid, x: -0.11, y: -0.02, yaw: 0.8, size: [0.02, 0.028, 0.02]}
  - {name: c06, shape: box, x: -0.035, y: -0.03, yaw: 0.4, size: [0.02, 0.02, 0.04]}
  - {name: c07, shape: cylinder, x: 0.04, y: -0.025, yaw: 0.0, size: [0.022, 0.022, 0.02]}
  - {name: c08, shape: box, x: 0.11, y: 0.0, yaw: -0.2, size: [0.018, 0.03, 0.035]}
  - {name: c09, shape: rounded_block, x: -0.10, y: 0.07, yaw: 0.0, size: [0.02, 0.025, 0.018]}
  - {name: c10, shape: cylinder, x: -0.02, y: 0.06, yaw: 0.0, size: [0.018, 0.018, 0.06]}
  - {name: c11, shape: box, x: 0.05, y: 0.065, yaw: 0.9, size: [0.02, 0.024, 0.022]}
  - {name: c12, shape: ellipsoid, x: 0.11, y: 0.09, yaw: 0.3, size: [0.02, 0.02, 0.02]}
