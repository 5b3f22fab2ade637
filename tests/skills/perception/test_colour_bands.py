"""The classical adapter's colour bands: listed in docs/skills.md, and `crux validate` reports
a variant whose part colour falls outside its prompt's band or near its edge, at the colour."""

from __future__ import annotations

import re
from pathlib import Path

from project import ROOT
from typer.testing import CliRunner

from crux.cli import app
from skills.perception.colour_segmentation import NAMED_HUES

TREE = str(ROOT / "trees" / "peg_insert_mppe.yaml")


def _validate(variant: Path) -> tuple[int, str]:
    args = ["validate", TREE, "--task", "peg_in_hole", "--variant", str(variant)]
    result = CliRunner().invoke(app, args)
    return result.exit_code, result.output


def test_the_docs_list_the_bands_the_adapter_accepts() -> None:
    page = (ROOT / "docs" / "skills.md").read_text()
    table = page.split("### Colour bands", 1)[1].split("\n\n", 3)[2]
    rows = re.findall(r"^\| ([a-z, ]+) \| (\d+)-(\d+) \|$", table, re.M)
    listed = {n: (int(lo), int(hi)) for names, lo, hi in rows for n in names.split(", ")}
    assert listed == NAMED_HUES


def test_an_orange_at_hue_20_is_reported_at_its_colour(tmp_path: Path) -> None:
    variant = tmp_path / "orange.yaml"
    variant.write_text(
        "variant: orange\ntask:\n  scene:\n    config:\n"
        "      peg_rgba: [0.95, 0.65, 0.05, 1.0]\n"  # OpenCV hue 20
        "  objects:\n    peg: {prompt: orange peg}\n"
    )
    code, out = _validate(variant)
    assert code == 2
    assert f"{variant}:5:17: objects.peg: its colour (peg_rgba [0.95, 0.65, 0.05]) for " in out
    assert (
        "is OpenCV hue 20, which the classical adapter calls 'yellow' (20-34), outside the " in out
    )
    assert "band 8-19: give the part a hue of 11-16 or name 'yellow' in the prompt" in out
    assert "orange 8-19, yellow 20-34" in out  # the bands, with what to do


def test_near_an_edge_grey_or_default_colours_are_reported_too(tmp_path: Path) -> None:
    edge = tmp_path / "edge.yaml"  # hue 18 of orange's 8-19, written in a flow mapping
    edge.write_text(
        "task:\n  scene: {config: {peg_rgba: [0.95, 0.58, 0.05, 1.0]}}\n"
        "  objects: {peg: {prompt: orange peg}}\n"
    )
    code, out = _validate(edge)
    assert code == 2 and f"{edge}:2:30:" in out
    assert "is OpenCV hue 18, 1 from the edge of the prompt's band 8-19" in out
    grey = tmp_path / "grey.yaml"
    grey.write_text("task:\n  scene: {config: {hole_rgba: [0.5, 0.5, 0.55, 1.0]}}\n")
    code, out = _validate(grey)
    assert code == 2 and "objects.hole: its colour (hole_rgba [0.5, 0.5, 0.55])" in out
    assert "has saturation 22 (OpenCV, 0-255), below the prompt's 130" in out
    prompt = tmp_path / "prompt.yaml"  # the scene's default (orange) peg, called green
    prompt.write_text("task:\n  objects:\n    peg:\n      prompt: green peg\n")
    code, out = _validate(prompt)
    assert code == 2 and f"{prompt}:4:15: objects.peg:" in out
    assert "which the classical adapter calls 'orange' (8-19)" in out
    fine = tmp_path / "fine.yaml"  # the same part under the oracle: no bands to meet
    fine.write_text(prompt.read_text() + "  perception: {adapter: oracle}\n")
    assert _validate(fine)[0] == 0


def test_every_shipped_task_and_variant_keeps_its_colours_inside_the_bands() -> None:
    trees = {"lego_stack": "lego_stack", "peg_in_hole": "peg_insert", "shelf_stock": "shelf_stock",
             "fan_cover": "fan_cover"}  # fmt: skip
    for task, tree in trees.items():
        args = ["validate", str(ROOT / "trees" / f"{tree}_mppe.yaml"), "--task", task]
        for variant in [None, *sorted((ROOT / "tasks" / task / "variants").glob("*.yaml"))]:
            out = CliRunner().invoke(app, [*args, *(["-V", str(variant)] if variant else [])])
            assert "objects." not in out.output, out.output
