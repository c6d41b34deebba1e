# All subscans of one scan-region goal, published by the image coordinator
# for segmentation once the set is complete.

std_msgs/Header header          # stamp: completion time; frame_id: the world frame
uint32 set_id                   # unique per scan-region goal
geometry_msgs/Pose world_from_region  # the scanned rectangle: origin at its centre, z up
float64 length_x                # extent of the rectangle along its x axis, metres
float64 length_y                # extent along its y axis, metres
Subscan[] subscans
