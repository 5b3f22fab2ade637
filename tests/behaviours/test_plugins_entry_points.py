"""A skill plugin for real: a tiny package with a `crux.behaviours` entry point is built and
installed into a temporary venv; its leaf is then validated, run and in the schema there.

The venv is made without pip and chained to this project's `.venv` by a `.pth` line that
calls `site.addsitedir` on it (so crux and its dependencies, the editable install included,
are importable without copying them); pip from `.venv` installs the plugin into it with
`--python`, offline, using the setuptools already installed.
"""

from __future__ import annotations

import json
import site
import subprocess
import sys
import textwrap
from pathlib import Path

from project import ROOT

PYPROJECT = """
[build-system]
requires = ["setuptools>=68"]
build-backend = "setuptools.build_meta"

[project]
name = "crux-blink"
version = "0.1.0"

[project.entry-points."crux.behaviours"]
blink = "crux_blink.leaves"

[tool.setuptools]
packages = ["crux_blink"]
"""

LEAVES = '''
"""A plugin leaf: blink the cell's stack light a number of times (one tick each)."""

from typing import Literal

from py_trees.common import Status
from pydantic import Field

from behaviours.leaf import Leaf, LeafConfig
from behaviours.registry import leaf


class BlinkConfig(LeafConfig):
    times: int = Field(ge=1, le=10, description="blinks, one per tick")
    colour: Literal["green", "amber", "red"] = "green"


@leaf("blink")
class Blink(Leaf[BlinkConfig]):
    """Blink the stack light `times` times, then succeed."""

    Config = BlinkConfig

    def initialise(self) -> None:
        self.count = 0

    def update(self) -> Status:
        self.count += 1
        self.feedback_message = f"{self.config.colour} blink {self.count}"
        return Status.SUCCESS if self.count >= self.config.times else Status.RUNNING
'''

GOOD = """
tree: signal
root:
  sequence:
    name: main
    children:
      - blink: {name: ready, times: 3, colour: amber}
      - log: {message: signalled}
"""

BAD = """
tree: signal
root:
  sequence:
    name: main
    children:
      - blink: {times: 0, colr: red}
      - blink
"""


def write(path: Path, text: str) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(textwrap.dedent(text).lstrip())
    return path


def run(python: Path, *args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [str(python), *args], cwd=ROOT, capture_output=True, text=True, timeout=120, check=False
    )


def crux(python: Path, *args: str) -> subprocess.CompletedProcess[str]:
    return run(python, "-c", "from crux.cli import app; app()", *args)


def test_plugin_leaf_is_validated_run_and_in_the_schema(tmp_path: Path) -> None:
    pkg = tmp_path / "crux-blink"
    write(pkg / "pyproject.toml", PYPROJECT)
    write(pkg / "crux_blink" / "__init__.py", '"""Stack-light leaves for Crux."""\n')
    write(pkg / "crux_blink" / "leaves.py", LEAVES)
    venv = tmp_path / "venv"
    made = run(Path(sys.executable), "-m", "venv", "--without-pip", str(venv))
    assert made.returncode == 0, made.stderr
    python = venv / "bin" / "python"
    target_site = Path(
        run(python, "-c", "import sysconfig; print(sysconfig.get_path('purelib'))").stdout.strip()
    )
    base_site = site.getsitepackages()[0]  # this .venv's
    (target_site / "_crux_base.pth").write_text(f"import site; site.addsitedir({base_site!r})\n")
    install = run(
        Path(sys.executable),
        "-m",
        "pip",
        "--python",
        str(python),
        "install",
        "--no-deps",
        "--no-build-isolation",
        "--no-index",
        "--quiet",
        str(pkg),
    )
    assert install.returncode == 0, install.stderr
    good, bad = write(tmp_path / "good.yaml", GOOD), write(tmp_path / "bad.yaml", BAD)

    ok = crux(python, "validate", str(good))
    assert ok.returncode == 0, ok.stderr
    assert f"{good}: ok" in ok.stdout

    wrong = crux(python, "validate", str(bad))
    assert wrong.returncode == 2
    text = wrong.stderr
    row = BAD.lstrip("\n").splitlines()[5]  # `- blink: {times: 0, colr: red}`, line 6
    times, colr = row.index("0") + 1, row.index("colr") + 1
    assert f"{bad}:6:{colr}: unknown param 'colr' for 'blink' [at main/blink_1]" in text
    assert "(did you mean 'colour'?)" in text
    assert f"{bad}:6:{times}: param 'times': Input should be greater than or equal to 1" in text
    assert f"{bad}:7:9: 'blink' needs param 'times' [at main/blink_2]" in text
    assert "3 problem(s)" in text

    ran = crux(python, "run", str(good), "--fast", "--runs", str(tmp_path / "runs"))
    assert ran.returncode == 0, ran.stderr
    assert "SUCCESS after 3 ticks" in ran.stdout  # three blinks, one per tick

    schema = json.loads(crux(python, "schema").stdout)
    node_types = schema["$defs"]["node"]["anyOf"][0]["allOf"][0]["properties"]
    assert node_types["blink"]["description"] == (
        "Blink the stack light `times` times, then succeed."
    )

    without = subprocess.run(  # the project's own environment has no such leaf
        [str(Path(sys.executable).parent / "crux"), "validate", str(good)],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=60,
        check=False,
    )
    assert without.returncode == 2 and "unknown node type 'blink'" in without.stderr
