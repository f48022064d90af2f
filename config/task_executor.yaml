# task-executor parameters. Sequences live in config/tasks/*.yaml.
goal_tolerance_m: 0.3          # the walk is done when the stance frame is this close to the goal
cloud: lidar                   # lidar | stereo: which cloud continuous walking segments (--cloud overrides)

planning:                      # how regions become a footstep-plan request
  foot_length_m: 0.25          # Atlas sole
  foot_width_m: 0.15
  shrink_for_foot: false       # footstep-planner keeps the whole (rotated) foot inside a region itself
  edge_margin_m: 0.0           # footstep-planner moves edges in itself, after cutting out the terrain above (config/footstep_planner.yaml)
  yaw_window_rad: 0.4          # with shrink_for_foot: regions hold the whole foot for yaw within this
  max_slope_deg: 25.0          # steeper regions are left out (atlas-sim falls on them)
  min_region_area_m2: 0.02
  carrot_distance_m: 1.0       # thesis Algorithm 3: the navigation goal 1 m ahead
  max_num_steps: 6             # short horizon: only the first steps of each plan normally run
  step_height_m: 0.10
  max_step_distance_m: 0.60    # commit check between consecutive foot centres
  max_step_dz_m: 0.26
  recovery_min_step_width_m: 0.16  # (soles 1 cm apart side by side) standing after walking.recovery_after_failures failed re-plans: step widths
  recovery_max_step_width_m: 0.47  # within these (atlas-bridge rejects beyond 0.14-0.48 m, atlas-sim falls beyond 0.10-0.50; nominal 0.18-0.38)
  recovery_max_forward_step_m: 0.38  # and forward reach (atlas-bridge 0.40, atlas-sim 0.45; nominal 0.35)

walking:
  commit_margin_s: 0.05        # commit at least this long before the swing foot lands
  standing_deadline_s: 10.0    # re-plan budget while standing (the first LIDAR sweep takes ~6 s)
  standing_retry_s: 0.5        # standing short of the goal with nothing in flight: re-plan after
  recovery_after_failures: 4   # standing: after this many failed re-plans in a row, plan with the recovery widths (0: never)
  standstill_cloud: lidar      # with --cloud stereo, plans from a standstill use the LIDAR sweep (the camera cannot see the ground at the feet); "same" for stereo throughout
  timeout_s: 900.0
  max_replans_without_progress: 80  # re-plans without the stance coming progress_m closer to the goal: the walk fails (0: never); lab walks shuffle up to 29
  progress_m: 0.05
