# terrain-segmentation as ./foothold replay runs it: only what differs from the service's
# defaults (config/terrain_segmentation.yaml). Every cloud the filters and fusion build,
# LIDAR sweep or fused stereo, is segmented and published, so the replay shows both.
service:
  source: both
  segment_every_cloud: true
