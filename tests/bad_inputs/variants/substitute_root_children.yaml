variant: every_child
substitute:
  "*/*": succeed
