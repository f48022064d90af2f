# Thesis Algorithm 3: re-plan at every foot lift-off until the goal is reached.
name: continuous walking
tasks:
  - {type: print, name: "announce", message: "continuous walking: re-planning at every lift-off"}
  - {type: continuous_walk, name: "walk to the goal", carrot_m: 1.0, max_steps: 6, timeout_s: 900}
