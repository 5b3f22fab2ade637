tree: unresolved_task
root:
  push_down: {force: "${task.push_down.forse}"}
