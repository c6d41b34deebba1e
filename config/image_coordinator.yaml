# Parameters of the image_coordinator node. Image coordinator: decomposes a region into n x m subscans, drives the scanner arm along them, triggers GUS and collects the subscan set.
image_coordinator:
  ros__parameters:
    # Width (X) of one subscan's imaging volume, metres (the paper's 135 mm).
    imaging_width: 0.135
    # Length (Y) of one subscan at the reference velocity, metres (the paper's 164 mm).
    imaging_length: 0.164
    # Height (Z) of the imaging volume, metres (the paper's 172 mm).
    imaging_height: 0.172
    # Scan velocity when a goal gives none, m/s (the paper's 4 cm/s).
    default_velocity: 0.04
    # Scan directions when a goal gives none (1, 2 or 4).
    default_directions: 2
    # Overlap between neighbouring subscans, metres.
    overlap: 0.01
