# multisense-sim while walking on fused stereo (./foothold demo --stereo): the MultiSense SL's
# full 15 Hz, which fusion averages into its volume.
camera:
  rate_hz: 15
