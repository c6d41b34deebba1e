# Parameters of the motion_coordinator node. Motion coordinator: executes one
# grasp at a time on the hand arm, watches the tactile sensors and backs off
# on any anomaly; runs the retrieval loop.
motion_coordinator:
  ros__parameters:
    # Cartesian speed near objects, m/s.
    approach_speed: 0.05
    # Cartesian speed in free space, m/s.
    transport_speed: 0.15
    # Outer-finger force that counts as an unexpected contact, newtons.
    contact_threshold: 0.3
    # Inner-finger force that counts as contact with the target, newtons.
    inner_contact_threshold: 0.5
    # Drop-off position [x, y, z] of the wrist in the world frame, metres (off the table).
    drop_off: [0.35, -0.4, 0.3]
    # Hand arm base [x, y, z, yaw] (the same as the arm's), for the reach check.
    hand_arm_base: [0.0, -0.65, 0.35, 0.0]
    # Closest |q5| to the wrist singularity accepted, radians.
    wrist_margin: 0.05
    # The hand arm's safe position [x, y, z] (tool pointing down), the
    # arm's: it returns there after each grasp, and the scanner may move
    # only while it is there.
    hand_safe_position: [0.0, -0.25, 0.6]
    # The arm driver's joint names, base to wrist (its joint_states and
    # follow_joint_trajectory).
    hand_joints: [hand_joint1, hand_joint2, hand_joint3, hand_joint4, hand_joint5, hand_joint6]
    # Fastest joint in a free move, rad/s.
    joint_velocity: 1.0
    # Joint acceleration of a free move, rad/s^2.
    joint_acceleration: 4.0
    # The tool's acceleration at the ends of a line, m/s^2.
    line_acceleration: 1.0
    # Time between the points of a trajectory, seconds.
    trajectory_period: 0.02
    # After a line that must keep the target held, the tactile readings
    # of this long are waited for before the inner sensors are checked,
    # seconds (an arm driver's result can come before the readings of
    # its last periods).
    settle_time: 0.2
    # Back-off distance up from where an anomaly stopped the hand, metres.
    back_off: 0.08
    # Silence of the hand arm's joint states that counts as the link to
    # its driver lost (a network partition, a stopped driver): a guarded
    # line is cancelled, the attempt ends once the link is back, and the
    # loop scans again; seconds, 0 = never.
    link_timeout: 1.0
    # Attempts of a retrieval goal when it gives none.
    default_max_attempts: 30
    # Region scanned when a retrieval goal gives a zero size: [x, y, z, length_x, length_y].
    default_region: [0.0, 0.0, 0.0, 0.3, 0.3]
    # The largest area a retrieval's region may grow to when a scan cuts an
    # object off, and the area of a whole-table goal: [x, y, z, length_x, length_y] (the table).
    max_region: [0.0, 0.0, 0.0, 0.6, 0.6]
    # Margin added around an object cut off by the region's edge when the region grows to see it, metres.
    look_around_margin: 0.06
    # Times the region may grow in one retrieval (0 = never look again).
    max_look_arounds: 3
    # A fresh scan's highest surface more than this above the height its
    # stripes cover makes the retrieval scan again covering it (plus this
    # margin); a surface within this of the top of the imaging volume may
    # stand above it, metres.
    higher_look_margin: 0.01
    # How much higher than the imaging volume's top the scan again images
    # when a surface reaches that top (the image coordinator adds a raised
    # layer of subscans), metres.
    higher_look_raise: 0.05
    # Times one retrieval may scan again for higher tops (0 = never).
    max_higher_looks: 2
    # Scan directions of the retrieval's scans (1, 2 or 4).
    scan_directions: 2
    # Scan velocity of the retrieval's scans, m/s.
    scan_velocity: 0.04
    # Simulated-to-wall time ratio of the arms (bounds the waits; 1 on hardware).
    # Ignored under use_sim_time: the waits then follow /clock.
    time_scale: 4.0
    # Folder for the run reports; empty = none.
    report_dir: ""
    # The simulator's ground truth (SceneObjects), compared with each scan's
    # fits in the report; empty = none (on hardware).
    ground_truth_topic: "/scene_sim/ground_truth"
    # The simulator's truth log (JSON in std_msgs/String), whose true
    # collisions the report lists; empty = none (on hardware).
    truth_log_topic: "/scene_sim/truth_log"
    # Stop the retrieval after this many unsuccessful attempts in a row
    # (the clutter benchmark's rounds stop at 2, as VGN's do); 0 = never.
    stop_after_failures: 0
    # Scan again after every successful retrieval (true), or only after
    # an anomaly, a failure, or when the scene carried over (the last scan
    # less the objects taken) has nothing graspable left (false: the
    # paper's least commitment).
    rescan_after_success: false
    # Screen every free move of the hand arm against the scene (the arm's
    # links, the hand and what it carries against the fitted objects and
    # the table), with a detour over the scene when the straight move
    # strikes something (false: unscreened, as before).
    screen_motions: true
    # Radii of the hand arm's upper arm, forearm and wrist links, metres
    # (capsules between its link frames, as the robot description draws them).
    arm_link_radii: [0.07, 0.06, 0.045]
    # Distance a screened move keeps from every object and the table, metres.
    motion_clearance: 0.01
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
    # Speed of a push's sweep (a plan with `push`), m/s.
    push_speed: 0.03
    # Pushes to singulate one retrieval makes at most (0 = none: a plan with
    # a push ends the retrieval as one with nothing graspable).
    max_pushes: 6
