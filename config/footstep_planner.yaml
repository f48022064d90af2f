# footstep-planner parameters (issue 6): Atlas defaults. Lengths in metres relative to the
# stance foot's frame, angles in radians, weights on [x y z roll pitch yaw].
foot_length_m: 0.25
foot_width_m: 0.15
nominal_forward_m: 0.25
max_forward_m: 0.35
max_backward_m: 0.20
min_width_m: 0.18
nominal_width_m: 0.26
max_width_m: 0.38
yaw_outward_rad: 0.39269908169872414   # pi/8
yaw_inward_rad: 0.01
max_step_up_m: 0.25
max_step_down_m: 0.25
max_steps: 10
min_steps: 1
horizon_steps: 10              # longer plans: a guide (best-first over exact footholds), then windows along it
window_steps: 6                # steps per window re-planned along the guide
rounded_reach: true            # four discs, the reach box with rounded corners: the two-disc lens cannot take
                               # forward 0.3 m at width 0.2 m, and on fused stereo the step from the DRC entry
                               # pallet's edge onto the ramp needs 0.33 m
relative_weights: [1, 1, 1, 0, 0, 0.05]
final_relative_weights: [10, 10, 10, 0, 0, 1]
goal_weights: [1000, 1000, 0, 0, 0, 100]
step_cost: 0.1                 # cost of each step taken (reward of a trimmed step)
max_slope_rad: 0.4363323129985824   # 25 deg: steeper faces make atlas-sim fall
yaw_sector_rad: 0.39269908169872414 # width of one piecewise-linear sin/cos sector
timeout_s: 0.15                # deadline per request (most walking plans are proven in under 65 ms)
threads: 2                     # the best-first phase dives on both cores (same plan as 1 thread; faster when a core is free)
# The service: the task executor stamps each request with the moment its re-plan asked for
# regions; a plan is due budget_s after that, so a slow segmentation shortens the planner's
# deadline (never below min_timeout_s) and the re-plan stays within the 200 ms goal.
request:
  budget_s: 0.19
  min_timeout_s: 0.05
approach_unreachable_goal: true  # a goal proven out of reach is still approached (status infeasible, with steps)
relative_gap: 0.001            # optimality gap at which a plan counts as optimal
goal_tolerance_m: 0.1          # a goal on a region counts as reached within this (stance centre)
# The service plans on segmented regions, whose edges are uncertain by a centimetre or two:
# cut out the terrain standing on a region with a small margin, then move every edge in by
# edge_margin_m (less on pieces barely longer than a foot, such as stair treads). One-shot
# runs take polygons as exact (edge 0, obstacle 0.06) unless given this file.
obstacle_margin_m: 0.02        # keep feet on a lower region this far from terrain standing on it
obstacle_margin_wide_m: 0.05   # ... and up to this far where the region has room (fused stereo edges lie 2-4 cm inside)
max_leaning_face_m: 0.2        # a tilted block's side face leans out over the region below along at most this (8 in cinder blocks)
edge_margin_m: 0.03            # then move every region edge in this far
# Each step's swing apex clears the highest region under the grown sole along its path
# (a ramp's near edge can stand higher than both footholds).
swing:
  clearance_m: 0.05            # sole above the highest terrain at the apex
  sole_margin_m: 0.03          # sole grown by this on every side for the sweep
