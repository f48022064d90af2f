# multisense-sim: the simulated Carnegie Robotics MultiSense SL on an Atlas.
# Every value here is also the built-in default (SimOptions::defaults()); a key left out keeps it.
# Poses are {xyz: [m], rpy_deg: [roll, pitch, yaw]} with R = Rz(yaw) Ry(pitch) Rx(roll),
# the child frame in the parent frame.

robot:
  pelvis_height_m: 0.85        # pelvis above the stance frame (the mean of the feet)
  stance_width_m: 0.26         # between the feet centres
  # The legs as the LIDAR sees them, in the pelvis frame (left then right): thigh, shin, foot.
  self_boxes:
    - {pose: {xyz: [0.0, 0.13, -0.22]},  size: [0.16, 0.14, 0.36]}
    - {pose: {xyz: [0.02, 0.13, -0.59]}, size: [0.12, 0.11, 0.36]}
    - {pose: {xyz: [0.04, 0.13, -0.81]}, size: [0.25, 0.15, 0.08]}
    - {pose: {xyz: [0.0, -0.13, -0.22]},  size: [0.16, 0.14, 0.36]}
    - {pose: {xyz: [0.02, -0.13, -0.59]}, size: [0.12, 0.11, 0.36]}
    - {pose: {xyz: [0.04, -0.13, -0.81]}, size: [0.25, 0.15, 0.08]}

head:
  pelvis_to_head: {xyz: [0.06, 0.0, 0.68], rpy_deg: [0, 40, 0]}        # neck pitched 40 deg down
  head_to_pre_spindle: {xyz: [0.03, 0.0, 0.09], rpy_deg: [0, 90, 0]}   # spindle axis = head x
  # The laser's centre beam lies along the spindle axis and its scan plane contains the axis,
  # so the Hokuyo's blind 90 degrees face back into the head.
  spindle_to_laser: {xyz: [0.0, 0.0, 0.035], rpy_deg: [0, -90, 0]}
  head_to_left_camera: {xyz: [0.05, 0.035, -0.01], rpy_deg: [-90, 0, -90]}  # z fwd, x right, y down

lidar:                          # Hokuyo UTM-30LX
  beams: 1081
  arc_deg: 270                  # rad0 = -arc/2, radstep = arc/(beams-1) = 0.25 deg
  line_rate_hz: 40              # one mirror turn per line; beams 17.36 us apart, 18.75 ms per line
  max_range_m: 30
  min_range_m: 0.1
  spindle_rpm: 5                # default; MULTISENSE_COMMAND.rpm changes it
  sweep_start_deg: 0            # one-shot sweeps: half a revolution from here
  range_sigma_near_m: 0.01      # range noise sigma, growing linearly ...
  range_sigma_far_m: 0.03       # ... to this at noise_far_range_m and beyond
  noise_far_range_m: 10
  intensity_scale: 4000
  self_observation: true        # the legs are seen, labelled 2 (self)
  flying_points:                # mixed returns where the footprint straddles a depth edge
    enabled: true
    footprint_deg: 0.25         # half-angle of the beam footprint
    min_depth_jump_m: 0.05
    probability: 0.7
  dropouts:
    enabled: true
    probability: 0.005
    grazing_deg: 80             # beyond this incidence ...
    grazing_probability: 0.5    # ... this many more returns are lost

camera:                         # left camera of the stereo pair, pinhole, no distortion
  width: 1024
  height: 544
  fx_px: 556.0                  # horizontal FOV 85 deg, vertical 52 deg
  fy_px: 556.0
  cx_px: 511.5
  cy_px: 271.5
  baseline_m: 0.07
  rate_hz: 15
  left_jpeg_quality: 90          # CAMERA's left image as JPEG (MJPEG), as the MultiSense driver sends it; 0 = raw GRAY
  min_disparity_px: 1.0         # farther than fx*b/1 = 39 m: no match
  max_disparity_px: 128         # nearer than fx*b/128 = 0.30 m: no match
  noise:                        # sub-pixel disparity noise
    sigma_min_px: 0.1           # surfaces facing the camera
    sigma_max_px: 0.3           # at slant_max_deg incidence and beyond
    slant_max_deg: 75
  wavy_edges:                   # foreground fattening over disparity edges
    enabled: true
    jump_px: 1.0
    amplitude_px: 3.0
    period_px: 40
  occlusion_holes: true         # no match where the right camera cannot see
  speckles:                     # blobs of spurious disparity (a 4000 px component filter removes them)
    enabled: true
    per_frame: 8
    min_area_px: 20
    max_area_px: 3000
    offset_min_px: 3
    offset_max_px: 15
  holes:                        # blobs with no match (low texture)
    enabled: true
    per_frame: 3
    min_area_px: 100
    max_area_px: 3000

truth:
  walkable_slope_deg: 25        # SIM_TRUTH_REGIONS and truth.json: faces no steeper than this
  min_points: 20                # truth.json lists faces with at least this many sweep returns
