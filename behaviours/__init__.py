"""py_trees leaves and decorators: thin wrappers that read params, call a skill, map its result."""
