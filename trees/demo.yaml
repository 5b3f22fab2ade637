# yaml-language-server: $schema=../schemas/tree.schema.json
# The demo job until the leaf skills exist: a pick-and-insert task shaped exactly like the
# real one, with robot-free stand-ins (`running` for a skill that takes N ticks, `set`/`check`
# for the flags skills will write). `make demo` runs it; `crux show trees/demo.yaml` draws it.
tree: demo_pick_insert
description: Pick a part, carry it to the fixture and insert it, with retries and a recovery.
params:
  part: {default: brick_2x4, description: object to pick (a name in the task spec later)}
  insert_budget: {default: 3.0, description: seconds allowed for the contact-rich insert}
root:
  sequence:
    name: pick_insert
    children:
      - log: {message: "task: insert ${params.part} into the fixture"}
      - retry:
          name: detect
          attempts: 3
          child:
            sequence:
              - wait: {name: settle_camera, seconds: 0.2}
              - running: {name: estimate_pose, ticks: 3}
              - set: {key: part_pose_known, value: true}
      - timeout:
          name: approach
          seconds: 2.0
          child:
            running: {name: move_to_pregrasp, ticks: 8}
      - sequence:
          name: grasp
          children:
            - set: {key: gripper_closed, value: false}
            - running: {name: close_gripper, ticks: 3}
            - set: {key: gripper_closed, value: true}
            - check: {name: holding, key: gripper_closed, equals: true}
      - guard:
          name: transport
          condition: {check: {name: still_holding, key: gripper_closed, equals: true}}
          child:
            running: {name: move_to_preinsert, ticks: 10}
      - subtree:
          name: insert
          file: subtrees/insert.yaml
          params: {part: "${params.part}", budget: "${params.insert_budget}"}
      - log: {message: "${params.part} inserted"}
