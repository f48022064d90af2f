# multisense-sim while walking on fused stereo (./foothold demo --stereo). The same file is
# lidar-filter's and fusion's --sensor-config (config/procman/foothold.pmd), so all three
# agree on the head.
camera:
  rate_hz: 15                  # the MultiSense SL's full rate, which fusion averages into its volume
head:
  # The neck pitched 15 deg further down than the default 40 (as DRC operators did to see
  # the footholds). With the camera's 52 deg vertical field of view the 40 deg neck sees the
  # ground only from 0.75 m ahead of the pelvis: on the DRC course the robot starts 0.4 m
  # from the first pallet and never sees its front edge, so it cannot step up. At 55 deg the
  # image spans the ground from 0.3 m to 2.75 m ahead.
  pelvis_to_head: {xyz: [0.06, 0.0, 0.68], rpy_deg: [0, 55, 0]}
