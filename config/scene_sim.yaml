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
