variant: inverted_condition
substitute:
  "**/seat/*/contact_guard":
    inverter: {child: {contact_guard: {max_force: 40.0}}}
