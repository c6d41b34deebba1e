# Parameters of the retrieval_planner node. Retrieval planner: strata, groups, convex hulls, approach and grasp selection, collision screening and transport height.
retrieval_planner:
  ros__parameters:
    # Grouping distance between object centroids in the x-y plane, metres.
    d_t: 0.12
    # Neighbour distance for lateral approaches (> d_t), metres.
    d_a: 0.20
    # Minimum a_z / a_x and a_z / a_y for a lateral approach.
    rho_min: 2.0
    # Minimum a_z for a lateral approach, metres.
    lateral_height: 0.06
    # Smallest approach cone for a lateral approach, radians.
    alpha_min: 0.6
    # Length the approach cone must be free for, metres.
    l_min: 0.15
    # Height difference that starts a new stratum, metres.
    strata_gap: 0.03
    # Leeway epsilon of the vertical-axis test |r_n . z| >= 1 - epsilon.
    vertical_epsilon: 0.05
    # Directory for a figure (PNG) of each plan; empty = none.
    figure_dir: ""
    # World rectangle every figure shows, [x_min, y_min, x_max, y_max], metres
    # (the same in all figures of a run: the table).
    figure_extent: [-0.3, -0.3, 0.3, 0.3]
    # Names the run in the figures' titles (the launcher sets the scene); empty = none.
    figure_label: ""
    # Object order: "paper" (strata, groups, hull layers) or "random" (a
    # seeded shuffle, for the benchmark's ablation).
    ordering: "paper"
    # Seed of the "random" ordering (mixed with the scene's object ids).
    order_seed: 0
    # Lateral approaches for tall thin objects (false: top grasps only).
    lateral_approaches: true
    # Collision screening of the finger boxes against the neighbours.
    collision_screening: true
    # Opening of the fingers beyond the object's sides tried when the hand's
    # nominal clearance collides, metres (0 = not tried).
    tight_clearance: 0.004
    # Largest difference between the reaches at which the three fingers
    # of a spherical grasp meet the object for the grasp to be offered,
    # metres (a large value: any, as the paper).
    max_spherical_reach_spread: 0.0015
    # Least depth a top grasp raised above the neighbours its fingers would
    # reach at the usual depth still grips down the target's side, metres
    # (0 = never raised; beyond the paper).
    raised_grasp_depth: 0.02
    # Height a raised grasp keeps its fingertips above the tops of the
    # neighbours it passes over, metres.
    raised_grasp_clearance: 0.005
    # The PENN hand's geometry.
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
    # Pushes to singulate a boxed-in object (beyond the paper): when nothing
    # is graspable, the shortest straight, low sweep of the closed hand that
    # moves one object so that a grasp exists (see nodes/retrieval_planner).
    push:
      # Push to singulate when nothing is graspable (false: never).
      enabled: true
      # Push distances tried, shortest first, metres.
      distances: [0.03, 0.05, 0.08]
      # Push directions tried, evenly spaced around the object.
      directions: 16
      # Clearance kept between the hand and everything else along the push (ahead
      # of and behind the fingers, around the palm), and between the fingertips
      # and the object's back at the start, metres.
      clearance: 0.008
      # Clearance kept between the pushed object, along its whole way, and its
      # neighbours, and beside the fingers' sweep and descent (across the push), metres.
      path_clearance: 0.003
      # Height of the fingertips above the plane of support during the sweep, metres.
      tip_height: 0.01
      # Friction coefficient between an object and the table assumed by the tipping test.
      friction: 0.5
      # Safety factor of the tipping test (< 1: the object slides well before it would tip).
      tip_margin: 0.8
      # Rectangle the pushed object must stay inside, [x_min, y_min, x_max, y_max], metres.
      extent: [-0.22, -0.22, 0.22, 0.22]
