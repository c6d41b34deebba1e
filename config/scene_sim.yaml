# Parameters of the scene_sim node. Scene and robot simulator: stands in for the scanner arm (a PUMA 560 carrying the laser-stripe scanner), the hand arm, the tactile sensors and the scene.
scene_sim:
  ros__parameters:
    # Name of the world frame (REP-103: x forward, y left, z up).
    world_frame: world
    # Simulated seconds per wall-clock second (> 0); larger runs faster than real time.
    time_scale: 1.0
    # Frame rate of the scanner's camera, Hz (the paper's 60 Hz video sampling).
    camera_rate_hz: 60.0
    # Scene to load (config/scenes/*.yaml); empty = none yet.
    scene_file: ""
