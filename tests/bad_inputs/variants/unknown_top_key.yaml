variant: typo
substitue:
  "**/seat/guarded": {release: {}}
