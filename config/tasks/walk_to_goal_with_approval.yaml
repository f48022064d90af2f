# Plan once to the goal, ask the operator to approve, then walk it.
name: walk to goal with approval
tasks:
  - {type: segment_terrain, name: "segment the terrain", timeout_s: 20}
  - {type: plan_footsteps, name: "plan to the goal", timeout_s: 20, max_steps: 20}
  - {type: prompt, name: "approve", message: "approve the footstep plan"}
  - {type: commit_plan, name: "commit the plan"}
  - {type: wait_execution, name: "walk the plan", timeout_s: 300}
