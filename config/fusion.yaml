# fusion: TSDF stereo depth fusion in a volume that follows the robot (services/fusion/README.md).
# Every value here is also the built-in default; a key left out keeps it.

fusion:
  voxel_size_m: 0.02
  volume_size_m: [4.0, 4.0, 2.0]   # rounded up to whole 8-voxel blocks: 4.00 x 4.00 x 2.08 m
  truncation_min_m: 0.04           # band per measurement: truncation_sigmas x stereo depth noise
  truncation_max_m: 0.16           #   z^2 disparity_sigma_px / (fx baseline), clamped to [min, max]
  truncation_sigmas: 3
  disparity_sigma_px: 0.2          # MultiSense SGM sub-pixel noise, 0.1-0.3 px
  max_weight: 64                   # running-average cap (frames)
  min_weight: 2                    # raycast and cloud need this many observations
  min_depth_m: 0.3
  max_depth_m: 5.0
  lookahead_m: 1.5                 # volume centre: ahead of the camera along its heading ...
  center_below_camera_m: 1.2       # ... and this far below it (0.76 m below the feet to 1.32 m above)
  recenter_distance_m: 0.5         # the volume moves once its wanted centre is this far off in x or y ...
  recenter_vertical_m: 0.2         # ... or this far in z (0.5 m kept the floor above the next tread down)
  block_sample_stride_px: 4        # block culling samples one pixel in 4 x 4
  raycast_stride_px: 2             # one ray per 2 x 2 pixels, the rest interpolated
  raycast_coarse_first: true       # first 4 x 4; the 2 x 2 rays only where those disagree
  threads: 2
  align:                           # frame-to-model check before each integration (TsdfFusion::align)
    enabled: true
    apply_correction: false        # false: the fitted correction only judges the frame; true: integrate with it
    stride_px: 12                  # one sample pixel in 12 x 12
    iterations: 5                  # Gauss-Newton steps on the fused distance field
    min_points: 150                # fewer samples on fused surface: a new view, integrated as given
    max_shift_m: 0.02              # a frame whose correction moves its samples this far along the surface's normal is not integrated (one log line)
    max_free_space_fraction: 0.05  # nor one with more samples than this in space seen empty
    outlier_bands: 0.9             # "in empty space": this many truncation bands in front of the surface
    reset_after_frames: 150        # this many rejected in a row restart the volume

reset_jump_m: 0.5                  # camera jumps larger than this restart the volume

service:
  publish: every_frame             # every_frame | on_request (SEGMENTATION_REQUEST)
  cloud: volume                    # STEREO_FUSED_CLOUD: volume (all fused surface) | view (raycast)
  max_pose_gap_s: 0.1              # POSE_BODY must be this close to the image time

octomap:                           # coarse occupancy (swing paths, occlusion); surfaces come from the TSDF
  resolution_m: 0.10               # a quarter of a cinder block; 5 cm costs ~8x more per sweep
  max_range_m: 8.0                 # rays are cleared up to this; the next steps lie within 4 m

# Used only when config/multisense_sim.yaml is absent (otherwise its camera and head keys win).
camera:
  width: 1024
  height: 544
  fx_px: 556.0
  fy_px: 556.0
  cx_px: 511.5
  cy_px: 271.5
  baseline_m: 0.07
head:
  pelvis_to_head: {xyz: [0.06, 0.0, 0.68], rpy_deg: [0, 40, 0]}
  head_to_left_camera: {xyz: [0.05, 0.035, -0.01], rpy_deg: [-90, 0, -90]}
