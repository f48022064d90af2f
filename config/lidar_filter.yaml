# lidar-filter: flying-point and self-observation rejection, world-frame sweeps
# (services/lidar_filter). Every key is optional; the values below are the defaults unless
# marked otherwise.

filter:
  min_range_m: 0.3            # closer returns are rejected (the UTM-30LX is unreliable there)
  max_range_m: 30.0           # farther (or 0) means "no return"
  flying_method: angle        # angle: thesis eq. 2.2 | range_delta: eq. 2.1 | off
  max_angle_deg: 9.0          # A_f of eq. 2.2 (see services/lidar_filter/RESULTS.md)
  max_range_delta_m: 0.1      # T_f of eq. 2.1
  rejected_range_m: 0.0       # written into SCAN_FREE for rejected returns
  # Self-observation boxes in the pelvis frame: the simulator's legs (multisense_sim.yaml
  # robot.self_boxes) grown by 3 cm on every side. Default: none.
  self_boxes:
    - {pose: {xyz: [0.0, 0.13, -0.22]}, size: [0.22, 0.20, 0.42]}    # left thigh
    - {pose: {xyz: [0.02, 0.13, -0.59]}, size: [0.18, 0.17, 0.42]}   # left shin
    - {pose: {xyz: [0.04, 0.13, -0.81]}, size: [0.31, 0.21, 0.14]}   # left foot
    - {pose: {xyz: [0.0, -0.13, -0.22]}, size: [0.22, 0.20, 0.42]}   # right thigh
    - {pose: {xyz: [0.02, -0.13, -0.59]}, size: [0.18, 0.17, 0.42]}  # right shin
    - {pose: {xyz: [0.04, -0.13, -0.81]}, size: [0.31, 0.21, 0.14]}  # right foot

timing:
  beam_interval_s: 1.7361111e-5  # 25 ms per mirror turn / 1440 steps (UTM-30LX)
  history_s: 2.0              # spindle and pose history kept
  max_wait_s: 0.25            # a line still without transforms this long after its end is dropped

# The head chain, the same keys and numbers as multisense_sim.yaml (a test checks they agree
# when that file exists). Default: identity.
head:
  pelvis_to_head: {xyz: [0.06, 0.0, 0.68], rpy_deg: [0, 40, 0]}
  head_to_pre_spindle: {xyz: [0.03, 0.0, 0.09], rpy_deg: [0, 90, 0]}
  spindle_to_laser: {xyz: [0.0, 0.0, 0.035], rpy_deg: [0, -90, 0]}
