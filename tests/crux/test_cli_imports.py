"""The commands that only read files never import torch (issue 21: it cost `crux --help`
2.6 of its 6.2 s): each runs in a real subprocess through the `crux` entry point, which then
reports whether torch is in `sys.modules`."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest
from project import ROOT

PROBE = """
import json, sys
from crux.__main__ import main
sys.argv = ["crux", *json.loads(sys.argv[1])]
try:
    main()
except SystemExit as stop:
    code = stop.code
else:
    code = 0
print(json.dumps({"code": code, "torch": "torch" in sys.modules}), file=sys.stderr)
"""

# the learned trees name a policy: validating them checks its files, not by loading them
LEARNED = ["trees/lego_stack.yaml", "--task", "lego_stack"]


@pytest.mark.parametrize(
    "args",
    [["--help"], ["validate", *LEARNED], ["show", *LEARNED], ["schema"], ["leaves"]],
    ids=["help", "validate", "show", "schema", "leaves"],
)
def test_reading_commands_leave_torch_out(args: list[str]) -> None:
    done = subprocess.run(
        [sys.executable, "-c", PROBE, json.dumps(args)],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=120,
        check=False,
    )
    report = json.loads(done.stderr.strip().splitlines()[-1])
    assert report["code"] in (0, None), done.stderr
    assert report["torch"] is False, f"crux {' '.join(args)} imported torch"
