description: a tall thin cylinder that needs a lateral approach, beside a short box
support_plane_z: 0.0
objects:
  - {name: bottle, shape: cylinder, x: 0.0, y: 0.0, yaw: 0.0, size: [0.018, 0.018, 0.075]}
  - {name: block, shape: box, x: 0.09, y: 0.06, yaw: 0.2, size: [0.02, 0.025, 0.02]}
