"""Issue 20: numbers, quaternions, core tags, includes and message size, beyond the corpus.

The corpus (tests/bad_inputs/, test_bad_inputs.py) shows one file per kind of mistake; these
tests pin the mechanisms behind them: every user-facing model derives from `UserModel`, the
include rule's edges (`..` inside the project, symlinks out of it, a variant's folder),
`--param` values through the real CLI, and the bound on what one `crux validate` prints.
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from pydantic import BaseModel, Field, ValidationError

from behaviours.registry import load_registry
from crux.compiler import validate_tree
from crux.problems import MAX_ECHO, MAX_SHOWN, Problems, echo
from crux.task import TaskFile
from crux.variants import load_variant
from skills.task_spec import Waypoint
from skills.user_model import UserModel

CRUX = str(Path(sys.executable).parent / "crux")


def _models(model: type[BaseModel]) -> set[type[BaseModel]]:
    """`model` and every model reachable through its fields' annotations."""
    found: set[type[BaseModel]] = set()
    todo: list[Any] = [model]
    while todo:
        item = todo.pop()
        if isinstance(item, type) and issubclass(item, BaseModel):
            if item in found:
                continue
            found.add(item)
            todo.extend(f.annotation for f in item.model_fields.values())
        else:
            todo.extend(getattr(item, "__args__", ()))
    return found


def test_every_user_facing_model_derives_from_user_model() -> None:
    """Leaf and construct configs and the task file (with the safety envelope and the fault
    models) all get the rules: a model added later on plain BaseModel fails here."""
    roots: list[type[BaseModel]] = [TaskFile, *(spec.config for spec in load_registry())]
    plain = sorted(
        m.__name__ for root in roots for m in _models(root) if not issubclass(m, UserModel)
    )
    assert plain == []


class _Sample(UserModel):
    count: int = 0
    size: float = 0.0
    pair: tuple[float, float] = (0.0, 0.0)
    either: int | str = 0
    free: dict[str, object] = Field(default_factory=dict)
    limit: float = Field(0.0, allow_inf_nan=True, description="inf: unbounded")


@pytest.mark.parametrize(
    "data",
    [
        {"count": True},
        {"size": False},
        {"pair": [1.0, True]},
        {"either": True},
        {"size": float("nan")},
        {"pair": [float("inf"), 0.0]},
        {"free": {"nested": [1.0, float("-inf")]}},
    ],
)
def test_booleans_and_non_finite_floats_are_refused_anywhere(data: dict[str, Any]) -> None:
    with pytest.raises(ValidationError):
        _Sample.model_validate(data)


def test_lax_numbers_stay_and_unbounded_is_opt_in() -> None:
    """Ints for floats and numpy scalars from code are still numbers; a field that says so
    takes inf."""
    sample = _Sample(count=np.int64(3), size=2, pair=(np.float64(1.5), 1), limit=float("inf"))
    assert (sample.count, sample.size, sample.pair, sample.limit) == (3, 2.0, (1.5, 1.0), np.inf)


def test_quaternions_are_normalised_or_refused() -> None:
    assert Waypoint(frame="base", p=(0, 0, 0), q=(2, 0, 0, 0)).q == (1.0, 0.0, 0.0, 0.0)
    written = (0.000617, 1.0, -6.5e-05, -0.000223)  # a demonstration's waypoint, 6 decimals
    assert Waypoint(frame="base", p=(0, 0, 0), q=written).q == written  # kept bit for bit
    with pytest.raises(ValidationError, match="has no direction"):
        Waypoint(frame="base", p=(0, 0, 0), q=(0, 0, 0, 1e-9))


def test_echo_escapes_and_cuts() -> None:
    assert echo("release\u200b") == "'release\\u200b'"
    assert echo("p\u0430rt") == "'p\\u0430rt'"  # a Cyrillic a
    long = echo("x" * 200_000)
    assert long.endswith("... (200000 characters)") and len(long) < MAX_ECHO + 40


def _write(path: Path, text: str) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(text)
    return path


def test_includes_may_go_up_inside_the_project(tmp_path: Path) -> None:
    """subtrees/a.yaml may include ../common.yaml: both are in the top tree's folder."""
    _write(tmp_path / "common.yaml", "root: succeed\n")
    _write(tmp_path / "subtrees" / "a.yaml", "root:\n  subtree: {file: ../common.yaml}\n")
    top = _write(tmp_path / "top.yaml", "root:\n  subtree: {file: subtrees/a.yaml}\n")
    assert validate_tree(top) == []


def test_an_include_through_a_symlink_out_of_the_project_is_refused(tmp_path: Path) -> None:
    outside = _write(tmp_path / "elsewhere" / "secret.yaml", "root: {not_a_node: {}}\n")
    project = tmp_path / "project"
    project.mkdir()
    (project / "link.yaml").symlink_to(outside)
    top = _write(project / "top.yaml", "root:\n  subtree: {file: link.yaml}\n")
    found = validate_tree(top)
    assert [(p.file, p.line, p.col) for p in found] == [(str(top), 2, 19)]
    assert "is outside the project" in found[0].message


def test_a_variants_substitution_may_include_from_its_own_folder(tmp_path: Path) -> None:
    """The variant's folder is part of the project for its substitutions; beyond it, not."""
    _write(tmp_path / "variants" / "extra.yaml", "root: succeed\n")
    _write(tmp_path / "elsewhere" / "far.yaml", "root: succeed\n")
    rules = {"ok": "extra.yaml", "far": "../elsewhere/far.yaml"}
    # two children: a variant replacing every child of the root would replace the tree
    tree = "root:\n  sequence: {name: main, children: [{succeed: {name: leaf}}, succeed]}\n"
    top = _write(tmp_path / "trees" / "top.yaml", tree)
    for name, include in rules.items():
        text = f'substitute:\n  "main/leaf":\n    subtree: {{file: {include}}}\n'
        vfile = _write(tmp_path / "variants" / f"{name}.yaml", text)
        problems = Problems()
        variant = load_variant(vfile, str(vfile), problems)
        assert variant is not None and not problems
        found = validate_tree(top, variant=variant)
        if name == "ok":
            assert found == []
        else:
            assert [(p.file, p.line, "outside the project" in p.message) for p in found] == [
                (str(vfile), 3, True)
            ]


def _crux(cwd: Path, *args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [CRUX, *args], cwd=cwd, capture_output=True, text=True, timeout=120, check=False
    )


BAD_PARAMS = [
    ('force=!!int "three"', "--param force:1:1: !!int 'three' is not an integer"),
    ("force=!!bool maybe", "--param force:1:1: !!bool 'maybe' is not a boolean"),
    ("force=[1,", "--param force:2:1: YAML syntax error"),
    ("force={a: 1, a: 2}", "--param force:1:8: duplicate key 'a'"),
    ('force=!!python/object/apply:os.system ["touch /tmp/crux_pwned_param"]', "is not allowed"),
]


def test_bad_param_values_exit_2_located_through_the_cli(tmp_path: Path) -> None:
    """Each bad `-p` value: exit 2, `--param NAME:LINE:COL`, the text quoted, no traceback,
    nothing constructed; `validate` and `run` alike."""
    tree = _write(tmp_path / "t.yaml", "params:\n  force: {default: 1.0}\nroot: succeed\n")
    for command in ("validate", "run"):
        for value, expected in BAD_PARAMS:
            done = _crux(tmp_path, command, str(tree), "-p", value)
            assert done.returncode == 2, (value, done.stderr)
            assert "Traceback" not in done.stderr
            lines = done.stderr.splitlines()
            assert any(line.startswith("--param force:") and expected in line for line in lines)
            assert f"(in --param force={echo(value.partition('=')[2])})" in done.stderr
    assert not Path("/tmp/crux_pwned_param").exists()
    good = _crux(tmp_path, "validate", str(tree), "-p", "force=2.5")
    assert good.returncode == 0, good.stderr


def test_output_of_one_validate_stays_bounded(tmp_path: Path) -> None:
    """A 200,000-character name, and a file with 60,000 problems: a few kB of output."""
    huge = _write(
        tmp_path / "huge.yaml",
        "root:\n  sequence:\n    - release: {name: " + "n" * 200_000 + "}\n"
        "    - ? " + "t" * 200_000 + "\n      : {}\n",
    )
    many = _write(tmp_path / "many.yaml", "root:\n  sequence:\n" + "    - nope\n" * 60_000)
    done = _crux(tmp_path, "validate", str(huge), str(many))
    assert done.returncode == 2
    assert "Traceback" not in done.stderr
    assert len(done.stderr) < 30_000
    lines = done.stderr.splitlines()
    assert sum(line.startswith(f"{many}:") and "nope" in line for line in lines) == MAX_SHOWN
    assert f"{many}: {60_000 - MAX_SHOWN} more problem(s) not shown" in lines
    assert any(line.startswith(f"{huge}:3:23: `name` ") for line in lines)
