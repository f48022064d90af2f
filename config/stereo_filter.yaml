# stereo-filter: disparity speckle removal (services/stereo_filter). Every key is optional;
# the values below are the defaults.

speckle:
  min_component_px: 4000      # connected components with fewer pixels are removed
  step_px: 1.0                # neighbours connect when their disparities differ by less
max_range_m: 0.0              # clear returns beyond this range; 0: no limit
compression_level: 1          # libdeflate level of CAMERA_FILTERED's DISPARITY_ZIPPED: 1 costs
                              # ~4.5 ms per 1024 x 544 frame; 0 (stored, 2.8x larger) ~0.1 ms

# The rectified left camera (the same keys and numbers as multisense_sim.yaml's camera):
# frames of another size are dropped, and max_range_m uses fx_px * baseline_m.
camera:
  width: 1024
  height: 544
  fx_px: 556.0
  fy_px: 556.0
  cx_px: 511.5
  cy_px: 271.5
  baseline_m: 0.07
