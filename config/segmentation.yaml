# Parameters of the segmentation node. Segmentation and superquadric fitting:
# merges a subscan set into one height map, thresholds, grows 8-connected
# regions and fits a superquadric to each.
segmentation:
  ros__parameters:
    # Height above the support plane a pixel needs to belong to an object, metres (the paper's 5 mm).
    height_threshold: 0.005
    # Regions with fewer map cells are dropped (the paper's 500 pixels).
    min_region_area: 500
    # Regions dropped by the area cut are reported (culled) from this area on, cells;
    # smaller ones are noise.
    min_reported_area: 40
    # A region within this distance of the scanned area's edge touches it (the
    # object may extend beyond the scan), metres.
    border_tolerance: 0.004
    # Radius of the erosion of the thresholded mask, cells (0 = none).
    erosion_radius: 1
    # Largest range image accepted, pixels.
    max_pixels: 16777216
    # Cell size of the merged height map, metres.
    merge_resolution: 0.0005
    # Margin of the merged map around the region, metres.
    map_margin: 0.01
    # A return differing from its neighbours by more than this is unsupported, metres.
    speckle_tolerance: 0.003
    # Supporting neighbours (of 8) a return needs to be kept.
    speckle_support: 3
    # Radial distance under which a point is explained by its superquadric, metres.
    inlier_distance: 0.002
    # Explained fraction below which a fit is poor (split, else an unidentified obstacle).
    min_fit_quality: 0.8
    # Height step that separates objects in contact when a poor region is split, metres.
    split_edge_height: 0.008
    # Explained fraction below which a split of the region is tried (kept
    # only when the parts explain more; at least min_fit_quality).
    split_below_quality: 0.95
    # Try to split poor regions holding touching objects (false: never, the
    # benchmark's ablation).
    split_touching: true
    # Points the fit uses at most (a deterministic subsample).
    max_fit_points: 800
    # Directory for the merged range image and superquadric PNGs; empty = none.
    figure_dir: ""
    # World rectangle every figure shows, [x_min, y_min, x_max, y_max], metres
    # (the same in all figures of a run: the table).
    figure_extent: [-0.3, -0.3, 0.3, 0.3]
    # Names the run in the figures' titles (the launcher sets the scene); empty = none.
    figure_label: ""
