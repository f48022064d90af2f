# multisense-sim while walking on fused stereo (./foothold demo --stereo). The same file is
# lidar-filter's and fusion's --sensor-config (config/procman/foothold.pmd), so all three
# agree on the head.
camera:
  rate_hz: 15                  # the MultiSense SL's full rate, which fusion averages into its volume
head:
  # The neck pitched 25 deg further down than the default 40 (as DRC operators did to see
  # the footholds). With the camera's 52 deg vertical field of view the 40 deg neck sees the
  # ground only from 0.75 m ahead of the pelvis: on the DRC course the robot starts 0.4 m
  # from the first pallet and never sees its front edge, so it cannot step up. At 55 deg the
  # image spans the ground from 0.3 m to 2.75 m ahead, but standing at a stair's nose it no
  # longer sees the back of the tread below, which is then only seen from a step further
  # back, with more of it hidden by the nose: fused treads came out 26.2-26.4 cm deep (true
  # 30) and no 25 cm sole fitted (two stereo stairs walks fell creeping off a nose). At 65 deg
  # the image reaches under the camera and out to about 1.9 m ahead; the treads below fuse
  # 28 cm deep, and the stereo flat, DRC, stairs and lab walks all reach the goal (README).
  pelvis_to_head: {xyz: [0.06, 0.0, 0.68], rpy_deg: [0, 65, 0]}
