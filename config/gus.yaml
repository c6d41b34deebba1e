# Parameters of the gus node. GUS range-image assembly: turns the stream of
# stripe frames into one range image per subscan.
gus:
  ros__parameters:
    # Frame rate of the camera, Hz (the paper's 60 Hz).
    camera_rate_hz: 60.0
    # Software projection correction (exact triangulation); false = the orthographic assumption.
    projection_correction: true
    # Grey level a column's brightest pixel needs to count as the stripe (1..255).
    min_peak: 40
    # Seconds to wait after STOP for frames still on their way.
    late_frame_grace: 1.0
    # Seconds after START without STOP before the subscan is reported as failed.
    subscan_timeout: 60.0
    # Geometry of the scanner head: its calibration, the same as the simulator's.
    scanner:
      # Laser source to support plane, metres.
      standoff: 0.40
      # Camera offset behind the laser plane, metres.
      baseline: 0.25
      # Camera height above the laser source, metres.
      camera_height: 0.05
      # Stripe width at the plane, metres (the paper's 135 mm).
      width: 0.135
      # Imaging volume height, metres (the paper's 172 mm).
      height: 0.172
      # Camera columns across the stripe (0.23 mm each at the plane).
      columns: 587
      # Height levels over the volume (0.672 mm each).
      levels: 256
      # Rows of margin below the plane and above the volume.
      margin: 8
