description: "seven objects, three tall cans among them (tall benchmark seed 8300): a lateral approach the planner offers is out of the hand arm's reach"
support_plane_z: 0.0
objects:
  - {name: o01, shape: cylinder, size: [0.0143, 0.0143, 0.0674], x: 0.0773, y: 0.0202, yaw: 0.0}
  - {name: o02, shape: cylinder, size: [0.0186, 0.0186, 0.0714], x: 0.0131, y: -0.0072, yaw: 0.0}
  - {name: o03, shape: cylinder, size: [0.017, 0.017, 0.067], x: 0.089, y: 0.0887, yaw: 0.0}
  - {name: o04, shape: ellipsoid, size: [0.0216, 0.0318, 0.0323], x: -0.0697, y: 0.0445, yaw: 0.7708}
  - {name: o05, shape: rounded_block, size: [0.0237, 0.0263, 0.0346], x: -0.0138, y: 0.0789, yaw: 0.794}
  - {name: o06, shape: cylinder, size: [0.0223, 0.0223, 0.0342], x: 0.0322, y: -0.0824, yaw: 1.3812}
  - {name: o07, shape: ellipsoid, size: [0.0221, 0.0196, 0.0322], x: -0.033, y: -0.0708, yaw: -1.8986}
