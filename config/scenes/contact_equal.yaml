description: two boxes of the same height in face-to-face contact, of different widths (one region, no height edge between them)
support_plane_z: 0.0
objects:
  - {name: wide_box, shape: box, x: -0.03, y: 0.0, yaw: 0.0, size: [0.03, 0.04, 0.025]}
  - {name: narrow_box, shape: box, x: 0.025, y: 0.005, yaw: 0.0, size: [0.025, 0.022, 0.025]}
