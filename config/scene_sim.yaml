# Parameters of the scene_sim node. Scene and robot simulator: stands in for
# the scanner arm (a PUMA 560 carrying the laser-stripe scanner), the scanner
# and the scene.
scene_sim:
  ros__parameters:
    # Name of the world frame (REP-103: x forward, y left, z up).
    world_frame: world
    # Simulated seconds per wall-clock second (> 0); larger runs faster than real time.
    time_scale: 4.0
    # Frame rate of the scanner's camera, Hz (the paper's 60 Hz video sampling).
    camera_rate_hz: 60.0
    # Scene to load: a path, or a name in config/scenes/ without .yaml.
    scene_file: demo
    # Seed of the sensor noise.
    seed: 1
    # Scanner arm base pose in the world: [x, y, z, yaw], metres and radians.
    scanner_arm_base: [0.0, 0.55, 0.35, 0.0]
    # Flange to scanner laser source, metres.
    scanner_tool_length: 0.10
    # Safe position of the scanner (laser source), world metres [x, y, z].
    scanner_safe_position: [0.0, 0.25, 0.6]
    # Closest |q5| to the wrist singularity the arm accepts, radians.
    wrist_margin: 0.05
    # Rate of /tf while the arm is idle, Hz.
    tf_rate_hz: 10.0
    # Rate of /clock (rosgraph_msgs/Clock: the simulated time, time_scale times
    # faster than the wall clock), wall-clock Hz; 0 = no /clock.
    clock_rate_hz: 100.0
    # Hand arm base pose in the world: [x, y, z, yaw], metres and radians.
    hand_arm_base: [0.0, -0.65, 0.35, 0.0]
    # Safe position of the hand arm's wrist, world metres [x, y, z].
    hand_safe_position: [0.0, -0.25, 0.6]
    # Control rate of the hand arm's trajectories, Hz.
    hand_rate_hz: 50.0
    # The hand arm is moved by another driver (a real arm's, or a stand-in):
    # the simulator then neither serves hand_arm/follow_joint_trajectory
    # nor publishes hand_arm/joint_states, but follows the joint states on
    # hand_arm/joint_states (remap it to the driver's) and moves the hand
    # through the scene with them.
    external_hand_arm: false
    # The joint names in the other driver's joint states, base to wrist
    # (external_hand_arm only).
    hand_joints: [hand_joint1, hand_joint2, hand_joint3, hand_joint4, hand_joint5, hand_joint6]
    # Outer-sensor force at which the hand pushes an object it touches aside
    # and a true collision is logged (without physics), newtons.
    contact_stop_force: 0.3
    # Grip force of each finger on a held object, newtons.
    grip_force: 5.0
    # The table's extent [x_min, x_max, y_min, y_max]: an object released outside it leaves the scene.
    table_extent: [-0.3, 0.3, -0.3, 0.3]
    # File the truth log (the JSON of ~/truth_log) is written to on every
    # change, for benchmarks; empty = none.
    truth_file: ""
    # File the simulator keeps its world in (objects and their poses, the
    # arms, the hand, the laser, the truth log) as it changes; a simulator
    # started with this file present resumes the world it holds (a driver
    # started again finds the cell as it was left); empty = none.
    world_file: ""
    # Geometry of the scanner head (the same as gus's).
    scanner:
      # Laser source to support plane, metres.
      standoff: 0.40
      # Camera offset behind the laser plane, metres.
      baseline: 0.25
      # Camera height above the laser source, metres.
      camera_height: 0.05
      # Stripe width at the plane, metres (the paper's 135 mm).
      width: 0.135
      # Imaging volume height, metres (the paper's 172 mm).
      height: 0.172
      # Camera columns across the stripe (0.23 mm each at the plane).
      columns: 587
      # Height levels over the volume (0.672 mm each).
      levels: 256
      # Rows of margin below the plane and above the volume.
      margin: 8
    # Sensor imperfections.
    noise:
      # Standard deviation of the pixel noise, grey levels.
      pixel_noise: 3.0
      # Peak brightness of the stripe, grey levels.
      stripe_peak: 200.0
      # Standard deviation of the stripe profile across rows, pixels.
      stripe_sigma: 1.2
      # Mean number of spurious speckles per frame.
      speckles_per_frame: 0.5
      # Probability that a frame is lost on the way.
      frame_drop_probability: 0.0
    # Geometry of the hand (the same as the planner's).
    hand:
      # Finger length from the palm to the fingertip, metres.
      finger_length: 0.09
      # Finger width (across the closing direction), metres.
      finger_width: 0.02
      # Finger thickness (along the closing direction), metres.
      finger_thickness: 0.015
      # Largest opening between opposing fingertips, metres.
      max_aperture: 0.13
      # Smallest width an enclosure (cylindrical, spherical) holds; below it a pinch, metres.
      min_enclosure_width: 0.02
      # Smallest width a pinch holds, metres.
      min_pinch_width: 0.004
      # Distance between the two coupled fingers at zero spread, metres.
      finger_spacing: 0.04
      # Largest spread of the coupled fingers, radians.
      max_spread: 1.5707963267948966
      # Radius of the palm, metres.
      palm_radius: 0.045
      # Palm to wrist centre, metres.
      palm_to_wrist: 0.10
      # Clearance kept around the object while the fingers open, metres.
      clearance: 0.01
      # Largest horizontal aspect ratio that still takes a spherical grasp.
      spherical_aspect: 1.3
    # The physical world (rapier3d-f64): objects are rigid bodies under gravity,
    # the fingers force-limited joints of the palm.
    physics:
      # Simulate rigid-body physics; false: the geometric hand of earlier
      # versions (a grasp holds when every finger touches the object).
      enabled: true
      # Physics time step, seconds.
      step: 0.004
      # Density of an object the scene gives none, kg/m^3.
      density: 700.0
      # Friction coefficient of an object the scene gives none.
      friction: 0.5
      # Restitution of an object the scene gives none.
      restitution: 0.05
      # Friction of the finger pads; a pad-object contact takes the smaller of the two.
      finger_friction: 1.0
      # Mass of one finger, kg.
      finger_mass: 0.05
      # Largest force of a finger held open or preshaped, newtons.
      finger_hold_force: 40.0
      # Speed of a closing finger, m/s.
      closing_speed: 0.05
      # Longest time the scene is given to come to rest after it is loaded or changed, seconds.
      settle_time: 2.0
      # Samples of a convex hull along each of the superquadric's two angles.
      hull_samples: 24
      # An object displaced further than this by a hand motion is logged as moved, metres.
      moved_threshold: 0.005
      # An object tilted further than this by a hand motion is logged as toppled, radians.
      topple_angle: 0.5
      # A contact of the robot (or the object it carries) with another object above this force is a true collision, newtons.
      collision_force: 0.3
      # Angular damping of the objects, 1/s: the rolling resistance the engine lacks.
      angular_damping: 0.5
      # Share of each contact's impulse of the last step the solver starts the next from, in (0, 1].
      warmstart: 0.99
