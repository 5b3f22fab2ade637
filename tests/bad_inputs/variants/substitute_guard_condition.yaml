variant: composite_condition
substitute:
  "**/guarded/contact_guard":
    sequence: [succeed, succeed]
