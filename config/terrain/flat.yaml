# Flat ground, no obstacles: the baseline. Tests the sensor models and the filters on the
# simplest scene (ground plane only: no flying points may appear), the stepping controller's
# timing, and the planner's straight walk to a goal 5 m ahead.
name: flat
ground_z: 0.0
boxes: []
start: [0, 0, 0]
goal: [5, 0]
