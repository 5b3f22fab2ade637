tree: misspelt_camera
root:
  detect: {object: hole, camera: wirst}
