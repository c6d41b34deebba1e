# One subscan of the laser-stripe range scanner: a height map taken along one
# fixed-velocity trajectory of the scanner arm, with the pose it was taken from.
#
# The range image follows REP-117/118: encoding 32FC1, values in metres, NaN
# where the scanner had no return (laser shadow or camera occlusion). Each
# value is the height of the surface above the support plane (the scanner's
# orthographic range image, after GUS's projection correction).
#
# Image axes: column u runs along image_from_world's +x (across the stripe),
# row v along +y (the scan direction). Pixel (u, v) covers the world point
#   world_from_image * (u * resolution_x, v * resolution_y, 0).

std_msgs/Header header             # stamp: start of the subscan; frame_id: the world frame
uint32 set_id                      # the subscan set (one scan-region goal) this belongs to
uint32 subscan_index               # index in the set: row-major over the n x m grid, then direction
uint32 grid_row                    # row i of the n x m grid (0-based)
uint32 grid_col                    # column j of the n x m grid (0-based)
uint32 direction_index             # 0 for the first scan direction, 1 for the next, ...
sensor_msgs/Image range_image      # 32FC1 heights in metres, NaN = no return
geometry_msgs/Pose world_from_image  # pose of pixel (0, 0)'s corner; x along columns, y along rows
float64 resolution_x               # metres per pixel across the stripe (columns)
float64 resolution_y               # metres per pixel along the scan (rows); follows the velocity
float64 resolution_z               # metres per height level of the sensor
geometry_msgs/Vector3 scan_direction  # unit vector of the scanner's motion, world frame
float64 scan_velocity              # m/s along scan_direction
uint32 frames_expected             # camera frames the trajectory should have produced
uint32 frames_received             # camera frames GUS actually assembled
