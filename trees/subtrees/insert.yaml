# yaml-language-server: $schema=../../schemas/tree.schema.json
# Contact-rich insert with a recovery: try the learned insert first; if it fails, push
# down; either way the Q-success check must confirm before the tree reports SUCCESS.
tree: insert
params:
  part: {description: object being inserted}
  budget: {default: 3.0, description: seconds allowed for the insert}
root:
  sequence:
    name: seat_and_confirm
    children:
      - fallback:
          name: seat
          children:
            - timeout:
                name: learned_insert
                seconds: ${params.budget}
                child:
                  running: {name: insert_policy, ticks: 6, then: failure}
            - running: {name: push_down, ticks: 4}
      - check: {name: q_success, key: gripper_closed, equals: true}
      - log: {message: "seated ${params.part}"}
