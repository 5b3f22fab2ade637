"""The robot-free job the live-viewer tests run: an approach, then a seat fallback whose
insert fails so push-down takes over (the tick counts are the tests' timeline)."""

LIVE_TREE = """\
tree: live_job
root:
  sequence:
    name: job
    children:
      - running: {name: approach, ticks: 15}
      - fallback:
          name: seat
          children:
            - running: {name: insert_policy, ticks: 10, then: failure}
            - running: {name: push_down, ticks: 35}
"""
LAST_TICK = 15 + 10 + 35  # push_down's 35 RUNNING ticks start in the tick insert_policy fails
