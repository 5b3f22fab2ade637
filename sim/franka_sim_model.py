"""The FR3 MJCF that the franka-sim protocol server accepts, written from `sim/assets/fr3.xml`.

franka-sim (the Franka network protocol over MuJoCo, run in its own venv) loads `$FR3_MJCF`
instead of fetching a model over the network; it derives a prefix from the joint names
(`fr3_joint1`..) and looks up bodies `fr3_link0`..`fr3_link7`. The cell's model names its
links `link0`..`link7`, so the copy renames those eight bodies and nothing else: the server's
arm is the cell's arm (same kinematics, limits and inertias), with no download.

`python -m sim.franka_sim_model OUT.xml` writes it (the Makefile and the test fixture do).
"""

from __future__ import annotations

import re
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

CELL_MJCF = Path(__file__).resolve().parent / "assets" / "fr3.xml"
LINK = re.compile(r"link[0-7]")
PREFIX = "fr3_"


def write_franka_sim_mjcf(out: Path, source: Path = CELL_MJCF) -> Path:
    """Write the cell's FR3 model with bodies `linkN` renamed `fr3_linkN` to `out`."""
    tree = ET.parse(source)  # the project's own file: plain MJCF, no entities
    renamed = 0
    for body in tree.getroot().iter("body"):
        name = body.get("name", "")
        if LINK.fullmatch(name):
            body.set("name", PREFIX + name)
            renamed += 1
    if renamed != 8:
        raise ValueError(f"{source}: expected bodies link0..link7, found {renamed} of them")
    out.parent.mkdir(parents=True, exist_ok=True)
    tree.write(out, encoding="utf-8", xml_declaration=True)
    return out


def main(argv: list[str]) -> int:
    if len(argv) != 1:
        print("usage: python -m sim.franka_sim_model OUT.xml", file=sys.stderr)
        return 2
    print(write_franka_sim_mjcf(Path(argv[0])))
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
