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
