# Parameters of the image_coordinator node. Image coordinator: decomposes a
# region into n x m subscans, drives the scanner arm along them, triggers GUS
# and collects the subscan set.
image_coordinator:
  ros__parameters:
    # Longest subscan line, metres (the paper's 164 mm imaging length).
    imaging_length: 0.164
    # Height up to which neighbouring stripes must overlap, metres (tops up
    # to it fall in no gap between two stripes).
    coverage_height: 0.06
    # Camera frame rate, Hz (the paper's 60 Hz).
    camera_rate_hz: 60.0
    # Scan velocity when a goal gives none, m/s (the paper's 4 cm/s).
    default_velocity: 0.04
    # Scan directions when a goal gives none (1, 2 or 4).
    default_directions: 2
    # Fastest scan velocity accepted, m/s.
    max_velocity: 0.5
    # Largest region side accepted, metres.
    max_length: 1.0
    # Most subscans in one set.
    max_subscans: 64
    # Retries of a subscan that failed or lost frames.
    max_retries: 2
    # The scanner arm's joint states silent this long (wall seconds) mean
    # the link to its driver is lost (a partition, a driver that stopped):
    # the move in flight is cancelled and the subscan fails (and is retried
    # once they are back); 0 = not watched.
    link_timeout: 2.0
    # Seconds to wait for GUS's range image after STOP.
    subscan_timeout: 10.0
    # Simulated-to-wall time ratio of the arm (bounds the waits; 1 on hardware).
    # Ignored under use_sim_time: the waits then follow /clock.
    time_scale: 4.0
    # Scanner arm base [x, y, z, yaw] (the same as the arm's), for the reach check.
    scanner_arm_base: [0.0, 0.55, 0.35, 0.0]
    # Flange to laser source, metres (the same as the arm's).
    scanner_tool_length: 0.10
    # Closest |q5| to the wrist singularity accepted, radians.
    wrist_margin: 0.05
    # The scanner's safe position (tool pointing down), the arm's: the arm
    # returns there after a scan, and the hand arm may move only while it is there.
    scanner_safe_position: [0.0, 0.25, 0.6]
    # The arm driver's joint names, base to wrist (its joint_states and
    # follow_joint_trajectory).
    scanner_joints: [scanner_joint1, scanner_joint2, scanner_joint3, scanner_joint4, scanner_joint5, scanner_joint6]
    # Fastest joint in a free move, rad/s.
    joint_velocity: 1.0
    # Joint acceleration of a free move, rad/s^2.
    joint_acceleration: 4.0
    # Time between the points of a free move's trajectory, seconds (a
    # subscan line has one per camera frame).
    trajectory_period: 0.02
    # Geometry of the scanner head (the same as gus's and the simulator's).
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
