# Parameters of the segmentation node. Segmentation and superquadric fitting: merges a subscan set into one height map, thresholds, grows 8-connected regions and fits a superquadric to each.
segmentation:
  ros__parameters:
    # Height above the support plane a pixel needs to belong to an object, metres (the paper's 5 mm).
    height_threshold: 0.005
    # Regions with fewer pixels are dropped (the paper's 500).
    min_region_area: 500
    # Radius of the erosion applied to each subscan, pixels (0 = none).
    erosion_radius: 1
    # Largest range image accepted, pixels.
    max_pixels: 16777216
