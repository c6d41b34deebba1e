description: a box, a rounded block and two upright eggs packed in a square a few millimetres apart (the packed family's seed 7023 after its one free object was taken); nothing is graspable, the eggs cannot be pushed (round bottoms roll), and the box's one way out passes 5 mm from an egg, so the closed hand pushes it with its face off the box's centre
support_plane_z: 0.0
objects:
  - {name: egg_tall, shape: ellipsoid, size: [0.021, 0.0278, 0.0366], x: 0.0756, y: -0.0084, yaw: -1.844}
  - {name: egg_small, shape: ellipsoid, size: [0.0206, 0.0226, 0.0179], x: 0.0833, y: 0.0332, yaw: -1.844}
  - {name: block, shape: rounded_block, size: [0.016, 0.0242, 0.0341], x: 0.0365, y: 0.0414, yaw: -1.844}
  - {name: box, shape: box, size: [0.0299, 0.0165, 0.0318], x: 0.0214, y: -0.0026, yaw: -1.844}
