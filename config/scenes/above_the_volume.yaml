description: a bottle 178 mm tall, above the scanner's 172 mm imaging volume (its top images no return), a rod 164 mm tall whose top falls between the default stripes, and a short box
support_plane_z: 0.0
objects:
  - {name: bottle, shape: cylinder, x: -0.06, y: -0.03, yaw: 0.0, size: [0.019, 0.019, 0.089]}
  - {name: rod, shape: cylinder, x: 0.05, y: -0.055, yaw: 0.0, size: [0.018, 0.018, 0.082]}
  - {name: block, shape: box, x: 0.04, y: 0.06, yaw: 0.2, size: [0.022, 0.028, 0.02]}
