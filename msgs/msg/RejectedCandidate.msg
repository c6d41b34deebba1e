# A grasp candidate the planner considered and did not choose, and why.

uint32 object_id
uint8 grasp_type                 # GraspPlan.GRASP_*
uint8 approach                   # GraspPlan.APPROACH_*
string reason                    # e.g. "finger box collides with object 4", "too large for the hand"
