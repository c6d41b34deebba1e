# How far a joint may be from its trajectory (FollowJointTrajectory's path
# and goal tolerances). 0 leaves the controller's default; a negative value
# means no limit.
string name
float64 position      # rad (revolute) or m (prismatic)
float64 velocity      # rad/s or m/s
float64 acceleration  # rad/s^2 or m/s^2
