variant: fixture_number
task:
  scene: {fixture: 1}
