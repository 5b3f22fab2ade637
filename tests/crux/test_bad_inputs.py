"""The bad-input corpus (issue 10) through real `crux` subprocesses.

Every file under tests/bad_inputs/ must fail with exit 2 and a `FILE:LINE:COL: message`
naming it (expected.yaml says where and what), never a traceback; nothing may run: no
`runs/` folder appears in the working directory and the simulator's robot module is never
imported (checked with `python -X importtime`). Trees are batched into one subprocess; task
specs and variants are batched as several CLI invocations in one process (see BATCH).
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest
import yaml
from project import ROOT

CORPUS = ROOT / "tests" / "bad_inputs"
EXPECTED = yaml.safe_load((CORPUS / "expected.yaml").read_text())
CRUX = str(Path(sys.executable).parent / "crux")
TASK = str(ROOT / "tasks" / "peg_in_hole" / "task.yaml")
TREE = str(ROOT / "trees" / "peg_insert_mppe.yaml")
ROBOT_MODULES = ("sim.sim_robot", "sim.scenes")  # imported only when a robot is built
MARK = "@@@ crux"
# `--task` takes one file, so task specs and variants are batched as several `crux validate`
# command lines through the real CLI (typer/click, `standalone_mode=False` returns the exit
# code) in one process: the 2 s import is paid once, not 29 times.
BATCH = f"""
import json, sys, traceback
from crux.cli import app
for args in json.loads(sys.argv[1]):
    print("{MARK}", file=sys.stderr, flush=True)
    try:
        rc = app(args, prog_name="crux", standalone_mode=False)
    except Exception:
        traceback.print_exc()
        rc = 1
    print(f"rc {{rc or 0}}", file=sys.stderr, flush=True)
"""


def crux(cwd: Path, *args: str) -> subprocess.CompletedProcess[str]:
    """`crux ARGS` in `cwd`, with import tracing so a built robot would show."""
    return subprocess.run(
        [sys.executable, "-X", "importtime", CRUX, *args],
        cwd=cwd,
        capture_output=True,
        text=True,
        timeout=120,
        check=False,
    )


def messages(done: subprocess.CompletedProcess[str]) -> list[str]:
    """stderr without import-time lines; fails on robot imports or a traceback."""
    lines = done.stderr.splitlines()
    imported = {
        line.rsplit("|", 1)[-1].strip() for line in lines if line.startswith("import time:")
    }
    assert not imported & set(ROBOT_MODULES), "a robot was built for a bad input"
    shown = [line for line in lines if not line.startswith("import time:")]
    assert not any("Traceback" in line for line in shown), "\n".join(shown)
    return shown


def expected_line(folder: Path, name: str, entry: dict[str, str]) -> tuple[str, str]:
    """(the `FILE:LINE:COL: ` prefix, the message fragment) of one corpus entry."""
    at = entry["at"]
    file = folder / name
    if at.count(":") == 2:
        other, at = at.split(":", 1)
        file = folder / other
    return f"{file}:{at}: ", entry["message"]


def assert_entry(shown: list[str], folder: Path, name: str, entry: dict) -> None:
    """The entry's problem is reported, and so is each of its `also` places (same run)."""
    assert_reported(shown, *expected_line(folder, name, entry))
    for at in entry.get("also", []):
        assert_reported(shown, f"{folder / name}:{at}: ", "")


def assert_reported(shown: list[str], prefix: str, fragment: str) -> None:
    hits = [line for line in shown if line.startswith(prefix)]
    assert hits, f"nothing reported at {prefix}\n" + "\n".join(shown)
    assert any(fragment in line for line in hits), f"{fragment!r} not in {hits}"


def assert_nothing_ran(cwd: Path) -> None:
    assert not (cwd / "runs").exists()
    assert list(cwd.iterdir()) == []


def test_corpus_is_complete() -> None:
    """Every corpus file has an expectation and the other way round; at least 40 inputs."""
    listed = {f"{kind}/{name}" for kind, entries in EXPECTED.items() for name in entries}
    on_disk = {
        f"{path.parent.name}/{path.name}" for path in CORPUS.glob("*/*.yaml") if path.is_file()
    }
    assert listed == on_disk
    assert len(listed) >= 40


def test_bad_trees_fail_with_located_problems(tmp_path: Path) -> None:
    folder = CORPUS / "trees"
    names = sorted(EXPECTED["trees"])
    done = crux(tmp_path, "validate", *(str(folder / n) for n in names), "--task", TASK)
    assert done.returncode == 2
    shown = messages(done)
    for name in names:
        assert_entry(shown, folder, name, EXPECTED["trees"][name])
        assert f"{folder / name}: ok" not in done.stdout
    assert not Path("/tmp/crux_pwned").exists()  # the python tags constructed nothing
    assert_nothing_ran(tmp_path)


@pytest.mark.parametrize("kind", ["tasks", "variants"])
def test_bad_specs_and_variants_fail_with_located_problems(tmp_path: Path, kind: str) -> None:
    folder = CORPUS / kind
    names = sorted(EXPECTED[kind])
    calls = []
    for name in names:
        file = str(folder / name)
        args = ["--task", file] if kind == "tasks" else ["--task", TASK, "--variant", file]
        calls.append(["validate", TREE, *args])
    done = subprocess.run(
        [sys.executable, "-X", "importtime", "-c", BATCH, json.dumps(calls)],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        timeout=120,
        check=False,
    )
    assert done.returncode == 0, done.stderr[-2000:]
    shown = messages(done)
    runs = "\n".join(shown).split(MARK)[1:]
    assert len(runs) == len(names)
    for name, run in zip(names, runs, strict=True):
        lines = run.strip().splitlines()
        assert lines[-1] == "rc 2", (name, lines)
        assert_entry(lines, folder, name, EXPECTED[kind][name])
    assert not Path("/tmp/crux_pwned").exists()
    assert_nothing_ran(tmp_path)


def test_trees_naming_damaged_policies_fail_at_the_param() -> None:
    """Damaged sidecars, headers, shapes: exit 2 at the tree's param naming the policy (for a
    policy passed down through a subtree: where the name was written). Run from the root,
    since policy paths are relative to the working directory."""
    folder = CORPUS / "policy_trees"
    names = sorted(EXPECTED["policy_trees"])
    rel = [str((folder / n).relative_to(ROOT)) for n in names]
    done = crux(ROOT, "validate", *rel, "--task", TASK)
    assert done.returncode == 2
    shown = messages(done)
    for name, shown_name in zip(names, rel, strict=True):
        entry = EXPECTED["policy_trees"][name]
        assert_entry(shown, Path(shown_name).parent, name, entry)
        assert f"{shown_name}: ok" not in done.stdout
    # the damaged policy passed to two leaves through the subtree: one problem, not two
    via = str((folder / "damaged_via_param.yaml").relative_to(ROOT))
    assert len([line for line in shown if line.startswith(f"{via}:")]) == 1


def test_huge_file_and_bad_tree_for_run_exit_2_before_anything_runs(tmp_path: Path) -> None:
    """A 2 MiB tree is refused by size (not parsed); `crux run` of bad trees starts nothing."""
    huge = tmp_path / "inputs" / "huge.yaml"
    huge.parent.mkdir()
    text = "tree: huge\nroot: {release: {}}\n" + "# padding\n" * 210_000
    huge.write_text(text)
    work = tmp_path / "work"
    work.mkdir()
    done = crux(work, "validate", str(huge))
    assert done.returncode == 2
    assert_reported(messages(done), f"{huge}:1:1: ", f"file is too large: {len(text)} bytes")
    bad = CORPUS / "trees" / "huge_force.yaml"
    done = crux(work, "run", str(bad), "--task", TASK, "--fast")
    assert done.returncode == 2
    assert_reported(
        messages(done), *expected_line(bad.parent, bad.name, EXPECTED["trees"][bad.name])
    )
    assert "SUCCESS" not in done.stdout and "FAILURE" not in done.stdout
    assert_nothing_ran(work)
