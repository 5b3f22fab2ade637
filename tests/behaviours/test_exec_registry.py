"""The node registry: the @leaf decorator's checks and plugins through real entry points."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest
from pydantic import BaseModel, ConfigDict

from behaviours.constructs import CONSTRUCTS
from behaviours.leaf import Leaf, LeafConfig
from behaviours.registry import (
    Children,
    Construct,
    LeafSpec,
    Registry,
    RegistryError,
    load_registry,
)

CRUX = str(Path(sys.executable).parent / "crux")


def test_constructs_and_leaves_are_one_table() -> None:
    """A registry starts with every construct, in the table's order; leaves follow by name."""
    registry = load_registry(plugins=False)
    specs = list(registry)
    assert specs[: len(CONSTRUCTS)] == list(CONSTRUCTS)
    assert all(isinstance(s, LeafSpec) for s in specs[len(CONSTRUCTS) :])
    assert registry.names() == sorted(s.name for s in specs)
    assert isinstance(registry.get("guard"), Construct) and registry.leaf("guard") is None
    assert registry.construct("wait") is None and registry.leaf("wait") is not None


def test_a_list_slot_checks_its_count() -> None:
    """A construct declares how many children its list slot takes; the slot says what is
    wrong, in the words the compiler reports."""
    assert Children().count_problem("sequence", 0) == "'sequence' needs at least one child"
    ranged = Children(least=2, most=3)
    assert ranged.count_problem("switch", 1) == "'switch' needs at least 2 children, found 1"
    assert ranged.count_problem("switch", 4) == "'switch' takes at most 3 children, found 4"
    assert [ranged.count_problem("switch", n) for n in (2, 3)] == [None, None]


def test_project_leaves_are_registered_with_their_configs() -> None:
    registry = load_registry(plugins=False)
    assert {"wait", "log", "set", "check", "succeed", "fail", "running"} <= set(registry.names())
    assert registry.get("wait").config.model_fields["seconds"].metadata  # ranged: ge/le


class _Good(LeafConfig):
    x: int = 1


class _Loose(BaseModel):
    model_config = ConfigDict(extra="ignore")


class _Named(LeafConfig):
    name: str = "x"


def _leaf(config: type[BaseModel]) -> type[Leaf]:
    return type("Made", (Leaf,), {"Config": config})


@pytest.mark.parametrize(
    ("name", "config", "error"),
    [
        ("sequence", _Good, "reserved"),
        ("not-an-identifier", _Good, "reserved or not an identifier"),
        ("loose", _Loose, "must subclass"),
        ("named", _Named, "'name' is reserved"),
    ],
)
def test_bad_registrations_are_refused(name: str, config: type[BaseModel], error: str) -> None:
    with pytest.raises(RegistryError, match=error):
        Registry().add(name, _leaf(config))


def test_a_name_cannot_be_taken_twice_but_re_adding_the_same_class_is_fine() -> None:
    registry = Registry()
    cls = _leaf(_Good)
    registry.add("thing", cls)
    registry.add("thing", cls)
    with pytest.raises(RegistryError, match="clashes"):
        registry.add("thing", _leaf(_Good))


def test_plugins_register_through_the_entry_point_group(tmp_path: Path) -> None:
    site = tmp_path / "site"
    site.mkdir()
    (site / "crux_plugin_demo.py").write_text(
        textwrap.dedent(
            """
            from py_trees.common import Status
            from pydantic import Field

            from behaviours.leaf import Leaf, LeafConfig
            from behaviours.registry import leaf


            class BeepConfig(LeafConfig):
                times: int = Field(ge=1, le=5)


            @leaf("beep")
            class Beep(Leaf[BeepConfig]):
                \"\"\"Beep a few times.\"\"\"

                Config = BeepConfig

                def update(self) -> Status:
                    return Status.SUCCESS


            class Honk(Leaf):
                \"\"\"Honk once.\"\"\"

                def update(self) -> Status:
                    return Status.SUCCESS


            def register(registry):
                registry.add("honk", Honk)
            """
        )
    )
    info = site / "crux_plugin_demo-0.1.dist-info"
    info.mkdir()
    (info / "METADATA").write_text("Metadata-Version: 2.1\nName: crux-plugin-demo\nVersion: 0.1\n")
    (info / "entry_points.txt").write_text(
        "[crux.behaviours]\nbeeps = crux_plugin_demo\nhonks = crux_plugin_demo:register\n"
    )
    tree = tmp_path / "t.yaml"
    tree.write_text(
        "root:\n  sequence:\n    - beep: {times: 2}\n    - honk\n    - beep: {times: 9}\n"
    )
    env = {**os.environ, "PYTHONPATH": str(site)}

    def crux(*args: str) -> subprocess.CompletedProcess[str]:
        return subprocess.run(
            [CRUX, *args], capture_output=True, text=True, env=env, timeout=60, check=False
        )

    done = crux("validate", str(tree))
    assert done.returncode == 2
    col = "    - beep: {times: 9}".index("9") + 1
    assert f"{tree}:5:{col}: param 'times': Input should be less than or equal to 5" in done.stderr
    assert "1 problem(s)" in done.stderr  # beep and honk themselves are known
    schema = json.loads(crux("schema").stdout)
    assert {"beep", "honk"} <= set(schema["$defs"]["node"]["anyOf"][0]["allOf"][0]["properties"])
    tree.write_text("root:\n  sequence:\n    - beep: {times: 2}\n    - honk\n")
    assert crux("run", str(tree), "--fast", "--runs", str(tmp_path / "runs")).returncode == 0
    # without the plugin on the path the names are unknown, with a hint
    plain = subprocess.run(
        [CRUX, "validate", str(tree)], capture_output=True, text=True, timeout=60, check=False
    )
    assert "unknown node type 'beep'" in plain.stderr
