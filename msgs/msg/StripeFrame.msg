# One camera frame of the laser-stripe scanner (the LOOKER), as a hardware
# driver or the simulator publishes it at the camera's frame rate (60 Hz
# nominal). GUS turns a stream of these into one range image per subscan.
#
# The image is the camera's view of the laser stripe: mono8, one column per
# stripe sample across the fan (width = stripe samples), rows along the
# triangulation direction. The stripe's row position in a column measures the
# height of the surface the laser hits there.

std_msgs/Header header           # stamp: exposure time; frame_id: the scanner frame
uint32 set_id                    # the subscan set this frame belongs to
uint32 subscan_index             # the subscan within the set
uint32 frame_index               # 0-based, consecutive within the subscan
sensor_msgs/Image image          # mono8 camera image of the stripe
geometry_msgs/Pose world_from_scanner  # scanner pose at exposure
