# atlas-bridge: plan splicing, safety checks and watchdogs between the stack and the robot
# (services/atlas_bridge). Every key is optional; the values below are the defaults.

limits:                       # a plan step beyond these is rejected; measured from the previous
  max_forward_m: 0.40         # step of the other foot in its heading frame. Between the
  max_backward_m: 0.25        # planner's comfortable limits and where atlas-sim falls.
  min_width_m: 0.14
  max_width_m: 0.48
  max_step_up_m: 0.28
  max_step_down_m: 0.28
  max_yaw_change_deg: 34

max_plan_steps: 40
state_timeout_s: 0.25         # ATLAS_STATE older than this stops stepping
standing_announce_period_s: 1.0  # while standing, re-announce the stance on NEXT_EXPECTED_DOUBLE_SUPPORT

timing:                       # for plan steps whose params leave the timing at 0
  swing_s: 3.0                # thesis: 4 s per step
  transfer_s: 1.0
  swing_height_m: 0.10
  min_swing_s: 0.6            # the fastest the robot accepts
  min_transfer_s: 0.2

status_rate_hz: 10            # PLAN_EXECUTION_STATUS, CONTROLLER_STATUS, FOOTSTEP_PLAN_PROGRESS
