# yaml-language-server: $schema=../schemas/tree.schema.json
# Autonomous data collection for the fan cover onto its base (one episode; `crux collect` repeats it):
# back to the fixture, perturb the target estimate, replay the demonstration with a randomised grasp offset, then explore
# the critical segment under `record`. Run: crux collect trees/fan_cover_collect.yaml ...
tree: fan_cover_collect
description: One collection episode - fixture reset, demonstration replay, pi_explore recorded.
params:
  p: {default: 0.8, description: probability of a random action}
  max_steps: {default: "${task.critical_segment.max_steps}", description: "truncation, ticks (the task's: 150 = 10 s at 15 Hz)"}
  estimate_error: {default: 0.008, description: "m: the target estimate's xy error, uniform in a disc"}
  estimate_yaw: {default: 0.05, description: "rad: the target estimate's yaw error, uniform"}
root:
  sequence:
    name: episode
    children:
      - reset_scene: {name: reset}
      # Deployment places the approach, the safe sphere and the wrist crop from an estimate:
      # collect under the same error (the goal and reward stay the fixture truth).
      - perturb_estimate:
          name: estimate
          object: base
          radius: "${params.estimate_error}"
          yaw: "${params.estimate_yaw}"
      - draw_grasp_offset: {name: ds_grasp, object: cover, x: 0.002}  # along the pads: the closing fingers re-centre y and yaw
      - release: {name: open}
      # The replay's free-space moves at 0.2 m/s (MP & PE trees: 0.1): 3 s less per episode,
      # same greedy success (5/5 seeds either way); the descent to the grasp stays at 3 cm/s.
      - approach_offset:
          name: pregrasp
          object: cover
          waypoint: "${task.waypoints.pregrasp}"
          speed: 0.2
      - approach_offset:
          name: descend
          object: cover
          waypoint: "${task.waypoints.grasp}"
          speed: 0.03
      - grasp: {name: close, object: cover, force: 70.0}
      - retreat: {name: lift, height: 0.08, speed: 0.2}
      - transport:
          name: to_preinsert
          target: base
          held: cover
          waypoint: "${task.waypoints.preinsert}"
          speed: 0.2
      - approach_until_contact: {name: touch, force_threshold: "${task.critical_segment.force_threshold}"}
      - record:
          name: record
          child:
            explore_insert:
              name: explore
              target: base
              held: cover
              waypoint: "${task.waypoints.insert}"
              segment: "${task.critical_segment}"
              p: "${params.p}"
              max_steps: "${params.max_steps}"
