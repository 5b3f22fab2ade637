"""Policies describe themselves: each sidecar and the safetensors metadata state the
observation keys in order with their widths, each action dimension's meaning and scale, the
control rate and the wrist crop; a policy trained for other actions is refused at file:line."""

from __future__ import annotations

import hashlib
import json
from pathlib import Path

import numpy as np
import pytest
from project import ROOT
from random_episodes import random_episode
from safetensors import safe_open
from safetensors.numpy import load_file
from skills_cell import task
from torch_threads import one_thread  # noqa: F401 (autouse fixture)
from typer.testing import CliRunner

from crux.cli import app
from skills.critical_segment import CriticalSegment
from skills.learning.agent import STATE_KEYS
from skills.learning.dataset import DatasetWriter, Episode
from skills.learning.interface import STATE_KEYS as DESCRIBED_KEYS
from skills.learning.interface import describe, mismatches
from skills.learning.policy_files import PolicyFileError, read_sidecar

# sha256 over (name, dtype, shape, bytes) of every tensor, sorted by name, of the shipped
# weights as trained (before their files gained the interface metadata): bit-for-bit the same
TRAINED = {
    "lego_stack": "1880d59190f54221f3cd79e5fc1d49d6ae6673b95c42bdf36e61b7c664592dd6",
    "peg_insert": "3c303989a7a9ba700fdf7859d87c34278018af262a6ebbc39f420c5ffbc83370",
    "shelf_stock": "d37bc118f075e701cfa0e8b634a294563eb89d4036a46fa8b71c9f7e995c5d94",
    "fan_cover": "8e0a5c25cb355b4e0fd4ed2462ee796d21eeb74c73495265e0beefe1489b0dfa",
}
TASKS = {"lego_stack": "lego_stack", "peg_insert": "peg_in_hole", "shelf_stock": "shelf_stock",
         "fan_cover": "fan_cover"}  # fmt: skip


def _tensor_digest(path: Path) -> str:
    h = hashlib.sha256()
    for name, array in sorted(load_file(str(path)).items()):
        h.update(f"{name}:{array.dtype}:{array.shape};".encode())
        h.update(array.tobytes())
    return h.hexdigest()


def _segment(name: str) -> CriticalSegment:
    return task(name)[1].critical_segment


@pytest.mark.parametrize("name", sorted(TRAINED))
def test_shipped_policies_describe_themselves_with_their_weights_unchanged(name: str) -> None:
    stem = ROOT / "policies" / name
    assert _tensor_digest(stem.with_suffix(".safetensors")) == TRAINED[name]
    info = read_sidecar(stem)  # sha256 and metadata agree with the sidecar
    assert info["control_rate_hz"] == 15.0
    assert info["wrist_crop"]["px"] == 64 and info["wrist_crop"]["radius"] > 0
    keys = [o["key"] for o in info["observation"]]
    assert keys == ["wrist", *STATE_KEYS] and tuple(DESCRIBED_KEYS) == STATE_KEYS
    widths = [o["width"] for o in info["observation"][1:]]
    assert sum(widths) == info["state_dim"] and info["observation"][-1]["columns"][1] == 22
    assert [a["name"] for a in info["action"]] == ["x", "y", "z", "yaw"]
    segment = _segment(TASKS[name])
    assert info["action"][0]["scale"] == segment.action_bounds.translation
    assert info["action"][3]["scale"] == segment.action_bounds.rotation
    assert info["action"][2]["contact_force"] == segment.insert_force
    assert mismatches(info, segment, 1.0 / 15.0) == []
    bounds = {**segment.action_bounds.model_dump(), "insert_force": segment.insert_force}
    assert {k: info[k] for k in ("control_rate_hz", "observation", "action")} == describe(
        64, 1.0 / 15.0, bounds
    )  # the words too: what `crux train` writes today
    with safe_open(str(stem.with_suffix(".safetensors")), "np") as f:
        stored = json.loads(f.metadata()["interface"])
    assert stored["action"] == info["action"] and stored["wrist_crop"] == info["wrist_crop"]


def test_crux_validate_refuses_a_policy_trained_for_other_actions(tmp_path: Path) -> None:
    variant = tmp_path / "fast.yaml"
    variant.write_text(
        "variant: fast\ntask:\n  critical_segment:\n    action_bounds: {translation: 0.004}\n"
    )
    tree = ROOT / "trees" / "lego_stack.yaml"
    args = ["validate", str(tree), "--task", "lego_stack", "--variant", str(variant)]
    result = CliRunner().invoke(app, args)
    assert result.exit_code == 2, result.output
    line = next(n for n, t in enumerate(tree.read_text().splitlines(), 1) if "policy:" in t)
    assert f"{tree}:{line}:" in result.output
    assert "lego_stack.json: the policy was trained with action_bounds.translation 0.002 m" in (
        result.output
    )
    assert "but the task's critical segment has 0.004" in result.output
    segment = _segment("lego_stack")
    info = read_sidecar(ROOT / "policies" / "lego_stack")
    assert "trained at 15 Hz, but the robot ticks at 30 Hz" in mismatches(info, segment, 1 / 30)[0]


SEGMENT = {"action_period": 1 / 15, "action_translation": 0.003, "action_rotation": 0.01,
           "action_insert_force": 12.0}  # what a collection records of its segment  # fmt: skip


def _episode(rng: np.random.Generator, steps: int, success: bool) -> Episode:
    return random_episode(rng, steps, success, SEGMENT)


def test_crux_train_writes_what_the_episodes_recorded(tmp_path: Path) -> None:
    data = tmp_path / "data" / "tiny"
    writer = DatasetWriter.create(data, crop_px=16, dataset_id="test/tiny-v0")
    rng = np.random.default_rng(0)
    for k in range(10):  # one held out
        writer.append(_episode(rng, 12, success=k % 3 == 0))
    out = tmp_path / "policies" / "tiny"
    args = ["train", str(data), "--out", str(out), "--steps", "2", "--batch-size", "16"]
    args += ["--no-image", "--set", "observations=[ft, prev_action]"]  # YAML, as in a tree
    result = CliRunner().invoke(app, args)
    assert result.exit_code == 0, result.output
    info = read_sidecar(out)
    assert info["wrist_crop"] is None and info["config"]["observations"] == ["ft", "prev_action"]
    assert [o["key"] for o in info["observation"]] == list(STATE_KEYS)  # the state vector
    assert info["control_rate_hz"] == 15.0
    scales = [(a["name"], a["scale"]) for a in info["action"]]
    assert scales == [("x", 0.003), ("y", 0.003), ("z", 0.003), ("yaw", 0.01)]
    assert info["action"][2]["contact_force"] == 12.0
    found = mismatches(info, _segment("lego_stack"))
    assert len(found) == 3, found
    assert "insert_force 12 N, but the task's critical segment has 10" in found[2]
    meta = out.with_suffix(".json")  # an edited sidecar no longer matches its weights
    edited = json.loads(meta.read_text())
    edited["action"][0]["scale"] = 0.002
    meta.write_text(json.dumps(edited))
    with pytest.raises(PolicyFileError, match="its metadata describes other observations"):
        read_sidecar(out)
