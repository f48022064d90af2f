# terrain-segmentation as the walking stack runs it (config/procman/foothold.pmd): only what
# differs from the service's defaults (config/terrain_segmentation.yaml, options.hpp).
segmentation:
  crop:
    radius_m: 3.0              # the planner looks 1 m ahead: segment only around the stance
  ground:
    report_as_region: true     # the courses' ground is walkable everywhere
service:
  source: both                 # keep both clouds; each request says which one to segment
  segment_every_cloud: false   # the task executor asks when it needs regions
