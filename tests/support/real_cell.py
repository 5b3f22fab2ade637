"""Tests that need a real robot cell: they run only when `CRUX_CELL` names a cell file (the
robot on the bench, docs/hardware.md "What only a real robot can test"), and skip otherwise,
in CI included.

    from real_cell import REAL_CELL, real_cell

    @REAL_CELL
    def test_x(): cell = real_cell() ...
"""

from __future__ import annotations

import os
from pathlib import Path

import pytest

REAL_CELL = pytest.mark.skipif(
    not os.environ.get("CRUX_CELL"), reason="needs a real robot: set CRUX_CELL=cells/FILE.yaml"
)


def real_cell() -> Path:
    """The cell file `CRUX_CELL` names (a test marked REAL_CELL runs only when it is set)."""
    return Path(os.environ["CRUX_CELL"])
