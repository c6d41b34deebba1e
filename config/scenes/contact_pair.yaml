description: two boxes of different heights in face-to-face contact (one region after thresholding)
support_plane_z: 0.0
objects:
  - {name: low_box, shape: box, x: -0.03, y: 0.0, yaw: 0.0, size: [0.03, 0.04, 0.02]}
  - {name: high_box, shape: box, x: 0.025, y: 0.0, yaw: 0.0, size: [0.025, 0.035, 0.045]}
