# The trigger that synchronises the range-image assembly with the scanner
# motion (the paper's serial-line trigger between robot host and GUS).
# START opens a subscan: GUS assembles the frames that follow into one range
# image; STOP closes it and makes GUS publish the subscan.

uint8 START = 0
uint8 STOP = 1

std_msgs/Header header           # stamp: trigger time; frame_id: the world frame
uint8 command                    # START or STOP
uint32 set_id
uint32 subscan_index
uint32 grid_row
uint32 grid_col
uint32 direction_index
geometry_msgs/Pose world_from_image  # pose of the range image's pixel (0, 0) corner
geometry_msgs/Vector3 scan_direction # unit vector of the motion, world frame
float64 scan_velocity            # m/s
float64 resolution_x             # metres per pixel across the stripe
float64 resolution_y             # metres per pixel along the scan (velocity / frame rate)
uint32 columns                   # range image width in pixels
uint32 frames_expected           # frames the trajectory will produce
