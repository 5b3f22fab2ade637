tree: attribute
root:
  guard:
    condition: {script_condition: {code: "{pose}.__class__ == 1"}}
    child: {release: {}}
