"""Variant overlays of a real task spec: deep merge, file:line errors in the variant file,
file names relative to the variant, the task's own variant files."""

from __future__ import annotations

import shutil
import textwrap
from pathlib import Path

import pytest
from project import ROOT

from crux.problems import Problem, Problems
from crux.task import load_task, parse_task, task_path
from crux.variants import load_variant
from crux.yaml_source import deep_merge

PEG = str(ROOT / "tasks" / "peg_in_hole" / "task.yaml")


def write(path: Path, text: str) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(textwrap.dedent(text).lstrip())
    return path


def line_col(path: Path, needle: str) -> tuple[int, int]:
    """1-based line and column of `needle` in the file as written (the expected location)."""
    for n, line in enumerate(path.read_text().splitlines(), 1):
        if needle in line:
            return n, line.index(needle) + 1
    raise AssertionError(f"{needle!r} not in {path}")


def load(variant_file: Path) -> tuple[dict | None, Problems]:
    problems = Problems()
    variant = load_variant(Path(PEG), str(variant_file), problems)
    if variant is None:
        return None, problems
    data, _ = load_task(PEG, problems, variant=variant)
    return data, problems


def only(problems: Problems) -> Problem:
    assert len(problems) == 1, [str(p) for p in problems]
    return problems[0]


def test_overlay_merges_deeply_and_keeps_what_it_does_not_name(tmp_path: Path) -> None:
    v = write(
        tmp_path / "green.yaml",
        """
        variant: green_peg
        task:
          scene: {config: {peg_rgba: [0.1, 0.65, 0.2, 1.0]}}  # the prompt's band: validated
          objects:
            peg: {prompt: green peg, colour: green}
          spiral: {force: 4.5}
        """,
    )
    data, problems = load(v)
    assert not problems and data is not None
    spec = parse_task(data)
    assert spec.objects["peg"].prompt == "green peg"
    assert spec.objects["peg"].colour == "green"
    assert spec.objects["peg"].yaw_symmetry_deg == 90  # from task.yaml, untouched
    assert spec.spiral.force == 4.5
    assert spec.spiral.pitch == 0.00015  # task.yaml's, kept beside the overridden force
    assert spec.objects["hole"].prompt == "blue hole block"


def test_unknown_and_invalid_overlay_keys_are_located_in_the_variant(tmp_path: Path) -> None:
    v = write(
        tmp_path / "bad.yaml",
        """
        task:
          objects:
            peg:
              colr: green
          spiral:
            force: 100
        """,
    )
    _, problems = load(v)
    by_line = {p.line: p for p in problems}
    assert len(problems) == 2, [str(p) for p in problems]
    colr = by_line[line_col(v, "colr")[0]]
    assert colr.file == str(v) and "unknown key 'objects.peg.colr'" in colr.message
    assert (colr.line, colr.col) == line_col(v, "colr")
    assert colr.hint == "did you mean 'colour'?"
    force = by_line[line_col(v, "100")[0]]
    assert "spiral.force" in force.message and "70" in force.message


def test_a_value_written_twice_is_located_at_the_copy_that_counts(tmp_path: Path) -> None:
    """A key written twice is a problem; the value checked is the last copy's (the data holds
    it), so a problem with that value points there, not at the first copy."""
    v = write(
        tmp_path / "twice.yaml",
        """
        task:
          spiral:
            force: 4.5
            force: 100
        """,
    )
    _, problems = load(v)
    twice = [p for p in problems if p.message.startswith("duplicate key 'force'")]
    force = [p for p in problems if "spiral.force" in p.message]
    assert len(twice) == 1 and len(force) == 1, [str(p) for p in problems]
    assert (force[0].line, force[0].col) == line_col(v, "100")


def test_a_new_object_missing_fields_is_blamed_on_the_variant(tmp_path: Path) -> None:
    v = write(
        tmp_path / "extra.yaml",
        """
        task:
          objects:
            pin: {prompt: yellow pin}
        """,
    )
    _, problems = load(v)
    assert problems and all(p.file == str(v) for p in problems)
    missing = {p.message for p in problems}
    assert "'objects.pin.mesh' is required" in missing
    assert "'objects.pin.colour' is required" in missing
    assert all(p.line == line_col(v, "{prompt")[0] for p in problems)


def test_meshes_are_relative_to_the_variant_file_and_must_exist(tmp_path: Path) -> None:
    shutil.copy(ROOT / "tasks" / "peg_in_hole" / "meshes" / "peg.stl", tmp_path / "other.stl")
    ok = write(tmp_path / "v" / "ok.yaml", "task: {objects: {peg: {mesh: ../other.stl}}}\n")
    data, problems = load(ok)
    assert not problems and data is not None
    assert data["objects"]["peg"]["mesh"] == str((tmp_path / "other.stl").resolve())
    gone = write(tmp_path / "v" / "gone.yaml", "task:\n  objects: {peg: {mesh: ../none.stl}}\n")
    problem = only(load(gone)[1])
    assert problem.file == str(gone) and "no mesh file" in problem.message
    assert (problem.line, problem.col) == line_col(gone, "../none.stl")


def test_variant_file_structure_errors(tmp_path: Path) -> None:
    v = write(
        tmp_path / "typo.yaml",
        """
        variant: typo
        substitutes: {}
        task: [1, 2]
        """,
    )
    _, problems = load(v)
    messages = {p.line: f"{p.message} ({p.hint})" for p in problems}
    assert "unknown top-level key 'substitutes'" in messages[2]
    assert "did you mean 'substitute'" in messages[2]
    assert "`task` must be a mapping" in messages[3]
    bad = write(tmp_path / "pattern.yaml", 'substitute: {"a//b": succeed, "x/a**": succeed}\n')
    _, problems = load(bad)
    assert sorted(p.message.split(":")[0] for p in problems) == [
        "bad path pattern 'a//b'",
        "bad path pattern 'x/a**'",
    ]


def test_variant_by_name_lists_the_known_ones() -> None:
    problems = Problems()
    assert load_variant(task_path(PEG), "no_such_variant", problems) is None
    problem = only(problems)
    assert problem.file.endswith("tasks/peg_in_hole/variants/no_such_variant.yaml")


@pytest.mark.parametrize(
    ("task", "variant"),
    [
        ("lego_stack", "brick_2x4"),
        ("lego_stack", "brick_2x2"),
        ("peg_in_hole", "square_peg"),
        ("peg_in_hole", "round_peg"),
    ],
)
def test_shipped_variants_load(task: str, variant: str) -> None:
    problems = Problems()
    path = ROOT / "tasks" / task / "task.yaml"
    chosen = load_variant(path, variant, problems)
    assert chosen is not None, [str(p) for p in problems]
    data, _ = load_task(str(path), problems, variant=chosen)
    assert data is not None and not problems, [str(p) for p in problems]
    base, _ = load_task(str(path), problems)
    assert base is not None
    assert deep_merge(base, chosen.overlay) == data  # nothing but the overlay changed
