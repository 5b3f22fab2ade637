tree: misspelt_camera_param
params:
  view: {default: overveiw}
root:
  detect: {object: peg, camera: "${params.view}"}
