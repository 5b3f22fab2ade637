"""Crux: the executive layer (CLI, tree language, registry, runner, trace, viewer, evaluation)."""
