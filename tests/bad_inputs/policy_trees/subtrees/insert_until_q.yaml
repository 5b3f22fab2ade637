# The learned insert and its Q check, both naming the policy given by the includer.
tree: insert_until_q
params:
  policy: {description: "policies/NAME"}
root:
  parallel:
    success: one
    children:
      - learned_insert:
          policy: "${params.policy}"
          target: hole
          held: peg
          waypoint: ${task.waypoints.insert}
          segment: ${task.critical_segment}
      - q_success: {held: peg, policy: "${params.policy}"}
