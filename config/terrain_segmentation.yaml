# terrain-segmentation (services/terrain_segmentation): thesis Algorithm 1 + 2.
# Every key is optional; the defaults (documented with units in
# services/terrain_segmentation/include/foothold/terrain_segmentation/options.hpp) are shown.
segmentation:
  threads: 2
  crop:
    radius_m: 0.0              # horizontal crop around the stance frame; 0 = off
  voxel:
    leaf_m: 0.005              # thesis: 0.5 cm
    max_points: 1000000        # after downsampling; the leaf doubles until the cloud fits
    max_input_points: 50000000 # larger clouds are refused
  up:                          # only for clouds without a pose (one-shot files)
    iterations: 300
    inlier_m: 0.02
    max_tilt_deg: 45.0
    sample_points: 4000
  ground:
    mode: band                 # band (thesis) | no_band (sloped ground) | off
    percentile: 0.05           # thesis: 5th percentile of height
    band_m: 0.05               # thesis: +-5 cm
    inlier_m: 0.02
    max_tilt_deg: 20.0
    iterations: 200
    sample_points: 4000
    report_as_region: false
  neighborhood:
    radius_m: 0.05             # thesis: 5 cm
    max_neighbors: 24
  normals:
    robust: true               # false: least-squares (PCA) normals
    ransac_iterations: 12
    inlier_m: 0.01
    early_exit_fraction: 0.9
    min_neighbors: 3
  filter:
    enabled: true
    max_angle_deg: 25.0        # thesis: 25 deg from horizontal
  grow:
    max_plane_distance_m: 0.015
    max_angle_deg: 10.0
    min_points: 40
    absorb_fragments: true     # merge a small neighbour (< 1/8 the size) lying within 1.5 cm of the plane
    fragment_centroid_distance_m: 0.005   # ... and only where 8 in 10 of its points' neighbourhoods lie on that plane
    split_creases: true        # cut adjacent regions of different tilt along the line where their planes meet
    min_crease_angle_deg: 3.0
    release_centroid_distance_m: 0.006    # points whose neighbourhood lies this far off the final plane are let go
    min_foot_lift_m: 0.005     # returns at the foot of a riser (neighbourhood centroid this far up) stay out of growing
    smooth_normals: false      # test normals of neighbourhood means (the walking overlay turns it on)
    max_gap_m: 0.0             # links longer than this must pass over surface returns (0: off; walking overlay 0.03)
  polygons:
    min_area_m2: 0.01
    min_width_m: 0.05          # narrower regions (single far scan lines) are dropped
    alpha_m: 0.05
    outline_resolution_m: 0.005
    simplify_m: 0.01
    notch_depth_m: 0.06        # tau, thesis 4.1.1
    min_piece_area_m2: 0.005

service:
  source: lidar                # lidar | stereo | both
  lidar_channel: LIDAR_SWEEP_CLOUD
  stereo_channel: STEREO_FUSED_CLOUD
  state_channel: EST_ROBOT_STATE
  request_channel: SEGMENTATION_REQUEST
  output_channel: TERRAIN_REGIONS
  segment_every_cloud: true    # publish (request_id 0) after every new cloud
  max_cloud_points: 10000000
  use_viewpoint: true          # fit polygons from points moved onto the plane along their beam
  sensor_in_pelvis_m: [0.14, 0.0, 0.73]   # the beams' origin (MultiSense head) in the pelvis frame
  # A PREPARE request's regions answer a later request whose stance is this close (the
  # robot lands within a few cm of its plan; the crop's edge moves as much).
  prepared_match_m: 0.03
  prepared_match_deg: 3.0
