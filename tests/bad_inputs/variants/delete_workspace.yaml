variant: no_workspace
task:
  safety: {workspace: null}
