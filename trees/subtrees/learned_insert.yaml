# yaml-language-server: $schema=../../schemas/tree.schema.json
tree: learned_insert
description: Transport above the target, move down until contact, then the learned insert until the Q-function says success.
params:
  target: {description: the object inserted into}
  held: {description: the grasped object}
  preinsert: {description: held object's pose above the target (target frame)}
  insert: {description: held object's pose when inserted (target frame)}
  policy: {description: "policies/NAME: the trained insert policy"}
  touch_travel: {default: 0.03, description: "m the touch descends before giving up (more than preinsert to insert where the part can drop in untouched)"}
root:
  sequence:
    name: learned
    children:
      - transport: {name: to_preinsert, target: "${params.target}", held: "${params.held}", waypoint: "${params.preinsert}"}
      # in free space: a drifting F/T bias would fake the touch (and `seated`'s travel from it)
      - tare: {name: tare_free}
      - approach_until_contact: {name: touch, force_threshold: "${task.critical_segment.force_threshold}", max_travel: "${params.touch_travel}"}
      - parallel:
          name: insert_until_q
          success: one
          failure: one
          decide: after_all  # a Q success in the tick the policy gives up still counts
          children:
            - learned_insert:
                name: policy
                policy: "${params.policy}"
                target: "${params.target}"
                held: "${params.held}"
                waypoint: "${params.insert}"
                segment: "${task.critical_segment}"  # the insert times out after its max_steps
            - q_success: {name: q_check, held: "${params.held}", policy: "${params.policy}"}
