variant: inf_velocity
task:
  critical_segment: {velocity: .inf}
