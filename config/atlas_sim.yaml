# atlas-sim: the simulated Atlas stepping controller (services/atlas_sim).
# Every key is optional; the values below are the defaults.

rate_hz: 200                  # ATLAS_STATE and ATLAS_STEP_FEEDBACK publication rate (>= 100)

contact:
  sole_length_m: 0.25         # Atlas sole, forward
  sole_width_m: 0.15
  samples_along: 26           # support is measured on this grid of vertical rays, about 1 cm apart
  samples_across: 16
  foot_height_m: 0.08         # foot box swept along the swing path
  swing_clearance_m: 0.01
  swing_shrink_m: 0.005
  swing_samples: 40

reach:                        # where the robot topples, from the stance foot's heading frame
  max_forward_m: 0.45
  max_backward_m: 0.30
  min_width_m: 0.10
  max_width_m: 0.50
  max_step_up_m: 0.30
  max_step_down_m: 0.30
  max_yaw_change_deg: 40

fall:
  min_support_fraction: 0.90  # of the sole on one planar face
  max_slope_deg: 25

timing:                       # thesis: 4 s per step; fastest accepted 0.6 s swing + 0.2 s transfer
  default_swing_s: 3.0
  default_transfer_s: 1.0
  min_swing_s: 0.6
  min_transfer_s: 0.2
  default_swing_height_m: 0.10
  max_swing_height_m: 0.50
  max_queue: 100

body:
  stance_width_m: 0.26        # start stance, between sole centres
  pelvis_height_m: 0.85
  weight_shift: 0.6

drift:                        # state-estimate drift, off by default
  enabled: false
  per_m: 0.01                 # error per metre of foot travel, along the motion
  yaw_deg_per_m: 0.3
