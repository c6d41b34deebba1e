# The scene as segmentation reports it after one subscan set.

std_msgs/Header header           # stamp: time of the subscan set; frame_id: the world frame
uint32 set_id                    # the subscan set the scene was computed from
float64 support_plane_z          # height of the support plane in the world frame, metres
SceneObject[] objects
CulledRegion[] culled            # regions dropped before fitting as smaller than min_region_area
float64 highest_surface          # height above the support plane of the merged map's highest surface (its 25 highest cells' lowest), metres; 0 = none
