# One object of the scene as segmentation sees it: a superquadric fitted to
# one region of the merged range image, or an unidentified obstacle.
#
# The 11 superquadric parameters follow the paper's convention: the centroid
# (x, y, z) in the world frame (metres); Euler angles (phi, theta, psi) in
# radians, Z-Y-Z convention as in Solina & Bajcsy: R = Rz(phi) Ry(theta) Rz(psi);
# semi-axes a1, a2, a3 (metres) along the superquadric frame's x, y, z axes;
# squareness e1 (along z) and e2 (in the x-y plane), dimensionless.

uint8 STATUS_FITTED = 0          # a superquadric explains the region well
uint8 STATUS_UNIDENTIFIED = 1    # poor fit: an obstacle known only by its bounding box

uint32 id                        # unique within one SceneObjects message
uint8 status                     # STATUS_FITTED or STATUS_UNIDENTIFIED
float64 x
float64 y
float64 z
float64 phi
float64 theta
float64 psi
float64 a1
float64 a2
float64 a3
float64 e1
float64 e2
float64 fit_residual             # RMS radial distance of the region's points to the surface, metres
float64 fit_quality              # goodness of fit in [0, 1]; 1 is a perfect fit
geometry_msgs/Point bbox_min     # world axis-aligned bounding box of the region's points
geometry_msgs/Point bbox_max
uint32 area_pixels               # region area in the merged range image
uint32 num_points                # 3D points the fit used
uint32 split_from                # id of the region this came from when a poor region was split; 0 = none
bool touches_border              # the region reaches the edge of the scanned area: the object may extend beyond it
