description: the demo - a tall cylinder, a lying cylinder, two boxes in contact and an ellipsoid
support_plane_z: 0.0
objects:
  - {name: tall_can, shape: cylinder, x: -0.07, y: 0.06, yaw: 0.0, size: [0.02, 0.02, 0.07]}
  - {name: log, shape: cylinder, x: 0.06, y: 0.07, yaw: 0.4, size: [0.018, 0.018, 0.05], lying: true}
  - {name: box_a, shape: box, x: -0.05, y: -0.07, yaw: 0.0, size: [0.025, 0.03, 0.02]}
  - {name: box_b, shape: box, x: 0.0, y: -0.07, yaw: 0.0, size: [0.025, 0.03, 0.035]}
  - {name: egg, shape: ellipsoid, x: 0.09, y: -0.04, yaw: 0.7, size: [0.022, 0.03, 0.022]}
