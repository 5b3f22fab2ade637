variant: included_condition
substitute:
  "mppe/place/insert/seat/guarded/contact_guard":
    subtree: {file: ../../../trees/subtrees/mppe_pick.yaml}
