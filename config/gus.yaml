# Parameters of the gus node. GUS range-image assembly: turns the stream of stripe frames into one range image per subscan.
gus:
  ros__parameters:
    # Frame rate of the camera, Hz.
    camera_rate_hz: 60.0
    # Metres per pixel across the stripe (the paper's 0.23 mm).
    resolution_x: 0.00023
    # Metres per height level (the paper's 0.672 mm).
    resolution_z: 0.000672
    # Height of the imaging volume, metres (the paper's 172 mm).
    imaging_height: 0.172
