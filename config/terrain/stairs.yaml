# A staircase: five steps up with rises of 15-20 cm on 30 cm treads, a 1 m landing at
# 0.86 m, and back down. Tests step-up/down limits, footholds on narrow treads (the 0.25 m
# foot on a 0.30 m tread), and vertical faces (riser flying points, stereo occlusions).
name: stairs
ground_z: 0.0
boxes:
  - {center: [1.15, 0, 0.075], size: [0.3, 1.2, 0.15]}   # step 1 up: rise 0.15 m
  - {center: [1.45, 0, 0.16], size: [0.3, 1.2, 0.32]}   # step 2 up: rise 0.17 m
  - {center: [1.75, 0, 0.26], size: [0.3, 1.2, 0.52]}   # step 3 up: rise 0.20 m
  - {center: [2.05, 0, 0.35], size: [0.3, 1.2, 0.7]}   # step 4 up: rise 0.18 m
  - {center: [2.35, 0, 0.43], size: [0.3, 1.2, 0.86]}   # step 5 up: rise 0.16 m
  - {center: [3, 0, 0.43], size: [1, 1.2, 0.86]}   # landing
  - {center: [3.65, 0, 0.35], size: [0.3, 1.2, 0.7]}   # step 1 down: drop 0.16 m
  - {center: [3.95, 0, 0.26], size: [0.3, 1.2, 0.52]}   # step 2 down: drop 0.18 m
  - {center: [4.25, 0, 0.16], size: [0.3, 1.2, 0.32]}   # step 3 down: drop 0.20 m
  - {center: [4.55, 0, 0.075], size: [0.3, 1.2, 0.15]}   # step 4 down: drop 0.17 m
start: [0, 0, 0]
goal: [5.5, 0]
