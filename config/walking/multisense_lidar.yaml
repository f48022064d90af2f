# multisense-sim while walking on the LIDAR sweep (./foothold demo without --stereo): nothing
# fuses stereo, so the camera runs at an operator-view rate. At 15 Hz it would cost the
# simulator about a third of a core and fill the run log with ~16 MB/s of images nobody uses.
camera:
  rate_hz: 1
