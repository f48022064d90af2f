# terrain-segmentation as the walking stack runs it (config/procman/foothold.pmd): only what
# differs from the service's defaults (config/terrain_segmentation.yaml, options.hpp).
segmentation:
  crop:
    radius_m: 2.0              # the planner looks 1 m ahead (6 steps, at most ~1.5 m): segment only around the stance
  ground:
    report_as_region: true     # the courses' ground is walkable everywhere
  # The LIDAR's ~1 cm range noise tilts a third of the robust normals on a top right ahead of
  # the robot past the filter and the normal test (the lab course's row 11 kept 0-60 % of its
  # tops): a 2 cm consensus band, and growing's normal test on neighbourhood-mean normals ...
  normals:
    inlier_m: 0.02
  grow:
    smooth_normals: true
    # ... which keep whole tops, so coplanar blocks then grew across their 4-5 cm cracks: a
    # link longer than 3 cm must pass over returns of the surface (segmentation README,
    # "Noisy tops and cracks").
    max_gap_m: 0.03
  polygons:
    # A sweep samples block tops 3-6 cm apart a few metres out: a 5 cm alpha shape is ragged
    # there and its notches cut one pallet side into 14-18 convex pieces mostly too small
    # for a foot (the DRC walk stalled on the peak that way). At 10 cm the same regions
    # come out as 1-7 pieces.
    alpha_m: 0.10
    notch_depth_m: 0.10        # tau: notches up to 10 cm (a foot is 15 cm wide) are kept
    # ... so coplanar blocks with a 4-5 cm crack between them (the lab course) come out as one
    # region whose pieces bridge the crack: cut them where the sweep sees into it.
    cracks:
      enabled: true
      # Seen from behind (the robot a metre past them) a 4 cm crack shows 5-6 cm of its wall.
      min_depth_m: 0.05
service:
  source: both                 # keep both clouds; each request says which one to segment
  segment_every_cloud: false   # the task executor asks when it needs regions
