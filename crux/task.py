"""Task specs as the executive sees them for now: any YAML mapping, found by path or name.

`--task T` is a path to a YAML file, or a name resolved to `tasks/<T>/task.yaml` under the
current directory. The leaf-skills issue adds the real task schema; here the spec is only
the namespace `${task...}` references resolve against.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import yaml

from crux.problems import Problems, did_you_mean
from crux.yaml_source import compose_file, to_python

TASKS_DIR = Path("tasks")


def task_path(spec: str) -> Path:
    """`spec` itself if it is a file or ends in .yaml, else tasks/<spec>/task.yaml."""
    path = Path(spec)
    if path.is_file() or path.suffix in (".yaml", ".yml"):
        return path
    return TASKS_DIR / spec / "task.yaml"


def load_task(spec: str, problems: Problems) -> tuple[dict[str, Any] | None, str]:
    """(task mapping, file shown in messages); None with problems when unusable."""
    path = task_path(spec)
    shown = str(path)
    if not path.is_file():
        known = [p.parent.name for p in TASKS_DIR.glob("*/task.yaml")]
        hint = did_you_mean(spec, known) if known else ""
        problems.at(shown, None, f"no task spec '{spec}' (looked for {shown})", hint=hint)
        return None, shown
    node = compose_file(path, shown, problems)
    if node is None:
        return None, shown
    if not isinstance(node, yaml.MappingNode):
        problems.at(shown, node.start_mark, "a task spec must be a mapping")
        return None, shown
    return to_python(node, lambda s: s.value), shown
