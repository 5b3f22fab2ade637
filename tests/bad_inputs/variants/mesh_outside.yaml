variant: outside_mesh
task:
  objects:
    peg: {mesh: /etc/hostname}
