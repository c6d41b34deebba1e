# Readings of the hand's tactile sensors.

std_msgs/Header header           # frame_id: the hand frame
float64[] outer_contacts         # contact force of each outer-finger sensor, newtons
float64[] inner_contacts         # contact force of each inner (grasp-side) sensor, newtons
