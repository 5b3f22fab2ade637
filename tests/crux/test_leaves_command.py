"""`crux leaves`: every node type of the registry with its help line and params."""

from __future__ import annotations

from typer.testing import CliRunner

from behaviours.registry import load_registry
from crux.cli import app


def test_crux_leaves_lists_every_node_type_with_its_params() -> None:
    result = CliRunner().invoke(app, ["leaves"])
    assert result.exit_code == 0, result.output
    headings = [line.split("  (")[0] for line in result.output.splitlines() if "  (" in line]
    assert headings == [spec.name for spec in load_registry()]  # each once, registry order
    blocks = {b.splitlines()[0].split("  (")[0]: b for b in result.output.split("\n\n")}
    insert = blocks["learned_insert"]
    assert insert.startswith("learned_insert  (leaf, behaviours.learned)\n  The trained actor")
    assert "  - policy: str, required; policies/NAME (.safetensors + .json)" in insert
    assert "  - crop_radius: float | null, default null; m about the target" in insert
    assert "  - damp_press: bool, default true;" in insert
    assert "retry  (construct; child: one node)" in blocks["retry"]
    assert "  - attempts: int | 'forever', required;" in blocks["retry"]
    assert "no params" in blocks["inverter"]


def test_crux_leaves_shows_the_named_types_and_refuses_unknown_ones() -> None:
    one = CliRunner().invoke(app, ["leaves", "q_success"])
    assert one.exit_code == 0 and one.output.startswith("q_success  (leaf, behaviours.learned)")
    assert "\n\n" not in one.output.strip()
    bad = CliRunner().invoke(app, ["leaves", "q_sucess"])
    assert bad.exit_code == 2, bad.output
    assert "unknown node type(s): q_sucess (did you mean 'q_success'?)" in bad.output


def test_a_help_line_is_the_docstrings_whole_first_sentence() -> None:
    """tare's first sentence wraps over three docstring lines: the help line is all of it."""
    tare = CliRunner().invoke(app, ["leaves", "tare"])
    assert tare.exit_code == 0, tare.output
    help_line = tare.output.splitlines()[1]
    assert help_line.startswith("  Tare the F/T where nothing touches the tool")
    assert "FAIL when the tared reading moved faster than `max_drift` N/s" in help_line
    assert help_line.endswith(".")  # the sentence's end, not the docstring line's
    grasp = load_registry().leaf("grasp")
    assert grasp is not None and grasp.summary == (
        "Close with a force; FAILURE when the fingers close on nothing."
    )  # cut at the first sentence's end
