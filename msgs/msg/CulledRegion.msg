# A region of the merged range image dropped before fitting because its area
# is below segmentation's min_region_area (the paper's area cut): too small
# to be grasped by the hand, reported so that nothing on the table goes
# unmentioned.

geometry_msgs/Point centroid     # world frame, metres (z: the region's highest point)
uint32 area_pixels               # region area in the merged range image
float64 area_m2                  # the same area in square metres
