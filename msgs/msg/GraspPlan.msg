# The next action of the retrieval: which object, how to approach it, which
# grasp, and the poses of the hand (the wrist frame, world coordinates), with
# the planner's rationale. graspable = false means nothing can be grasped now;
# rejected then says why for every candidate.
#
# push = true (beyond the paper; graspable is then false): every candidate is
# boxed in, and the plan is a push to singulate object_id: the closed hand,
# pointing down, goes down at pre_grasp_pose (its fingertips behind the
# object), sweeps straight to grasp_pose, pushing the object push_distance
# along the sweep, backs off and rises to lift_pose; then the scene is scanned
# again. expected_gap: the free space the push is expected to open around the
# object (the least distance to a neighbour after it), metres.

uint8 GRASP_NONE = 0
uint8 GRASP_SPHERICAL = 1
uint8 GRASP_CYLINDRICAL = 2
uint8 GRASP_PINCH = 3

uint8 APPROACH_TOP = 0           # normal to the plane of support
uint8 APPROACH_LATERAL = 1       # parallel to the plane of support

std_msgs/Header header           # stamp: that of the scene planned from (its subscan set); frame_id: the world frame
uint32 set_id                    # the scene (subscan set) the plan was made from
bool graspable                   # false: nothing graspable; see rejected
uint32 object_id
uint8 grasp_type
uint8 approach
geometry_msgs/Pose pre_grasp_pose   # wrist pose before enclosure, backed off along the tool's -z
geometry_msgs/Pose grasp_pose       # wrist pose at enclosure
geometry_msgs/Pose lift_pose        # wrist pose after lifting to the transport height; an offset from grasp_pose in x, y (a draw-away from a neighbour the object touches) is made within the first 3 mm of the rise
HandPreshape preshape
float64 transport_height         # wrist height for transport above the plane, metres
float64 stability                # the chosen grasp's stability score (higher is more stable)
uint32 stratum                   # height stratum of the object, 0 = tallest
uint32 group                     # distance group within the stratum
uint32 hull_layer                # onion layer within the group, 0 = outer hull
float64 hull_angle               # interior hull angle at the object, radians (pi for a lone object)
RejectedCandidate[] rejected
bool push                        # a push to singulate object_id, not a grasp (see above)
uint32[] push_along_ids          # objects the pushed one pushes along in turn (a row), all moved push_distance
float64 push_distance            # how far the push moves the object, metres
float64 expected_gap             # least distance from the pushed object to a neighbour after the push, metres
