"""What a policy reads and what its actions mean, stated in its sidecar and safetensors metadata.

A policy file alone must say how to drive it: the state keys in order with their widths and
meaning (the state vector is them concatenated), the wrist image, each action dimension's
meaning and scale, and the control rate; the wrist crop is the sidecar's `wrist_crop`.
`crux train` writes this from what the dataset was collected with (the episodes record their
period, action bounds and insert force), and the learned insert and `crux validate` compare it
with the task's critical segment, so a policy trained for other bounds is refused before it
moves a robot instead of moving it twice as far per action. No torch here: validation reads it.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any, get_args

from skills.critical_segment import CriticalSegment
from skills.learning.config import StateKey
from skills.learning.dataset import observation_space

STATE_KEYS: tuple[str, ...] = get_args(StateKey)  # the state vector's order (agent.STATE_KEYS)
IMAGE_KEY = "wrist"
STATE_MEANING = {
    "ft": "tared wrench at the TCP, base frame, that the robot exerts (pressing down reads "
    "fz < 0): fx fy fz N, tx ty tz N m",
    "ctrl_error": "impedance target minus TCP, base frame: x y z m, rx ry rz rad (clipped)",
    "ee_velocity": "TCP twist, base frame: vx vy vz m/s, wx wy wz rad/s",
    "prev_action": "the previous tick's action (x, y, z, yaw; zeros at the first tick)",
}
IMAGE_MEANING = (
    "RGB crop of the wrist camera about the critical region (wrist_crop: px side, radius m); "
    "resized to config.image_px for the encoder"
)
ACTION_NAMES = ("x", "y", "z", "yaw")
ACTION_MEANING = {
    "x": "TCP velocity along base x",
    "y": "TCP velocity along base y",
    "z": "TCP velocity along base z in free space; once in contact presses "
    "contact_force * (1 - a) / 2 along -z (a = -1 presses fully, +1 floats)",
    "yaw": "TCP yaw rate about base z",
}


def describe(
    crop_px: int | None, period: float | None, bounds: Mapping[str, float | None]
) -> dict[str, Any]:
    """The sidecar's `control_rate_hz`, `observation` and `action` for a policy trained on
    crops of `crop_px` (None: no image) at `period` s per tick, with `bounds`
    (`translation` m and `rotation` rad per tick at |a| = 1, `insert_force` N); None where the
    dataset did not record it."""
    space = observation_space(crop_px or 8)
    observation: list[dict[str, Any]] = []
    if crop_px is not None:
        shape = [int(d) for d in space[IMAGE_KEY].shape or ()]
        observation.append(
            {"key": IMAGE_KEY, "shape": shape, "dtype": "uint8", "meaning": IMAGE_MEANING}
        )
    start = 0
    for key in STATE_KEYS:
        width = int((space[key].shape or (0,))[0])
        observation.append(
            {"key": key, "width": width, "columns": [start, start + width],
             "meaning": STATE_MEANING[key]}
        )  # fmt: skip
        start += width
    t, r = bounds.get("translation"), bounds.get("rotation")
    action: list[dict[str, Any]] = [
        {"dim": i, "name": name, "meaning": ACTION_MEANING[name], "range": [-1.0, 1.0],
         "scale": r if name == "yaw" else t,
         "unit": "rad per tick at |a| = 1" if name == "yaw" else "m per tick at |a| = 1"}
        for i, name in enumerate(ACTION_NAMES)
    ]  # fmt: skip
    action[2]["contact_force"] = bounds.get("insert_force")
    return {
        "control_rate_hz": None if period is None else round(1.0 / period, 9),
        "observation": observation,
        "action": action,
    }


def mismatches(
    info: Mapping[str, Any], segment: CriticalSegment, period: float | None = None
) -> list[str]:
    """What in the policy's description (its sidecar `info`) disagrees with the task's
    critical segment and, when given, the robot's control period; empty for a policy that
    fits, or one trained before policies described themselves (nothing to compare)."""
    action = info.get("action")
    if not isinstance(action, list) or len(action) != len(ACTION_NAMES):
        return []
    out: list[str] = []
    crop = info.get("wrist_crop") or {}
    expected = describe(crop.get("px"), None, {})["observation"]
    found = [(o.get("key"), o.get("width"), o.get("shape")) for o in info.get("observation", [])]
    if found != [(o["key"], o.get("width"), o.get("shape")) for o in expected]:
        shown = ", ".join(f"{k}[{w or s}]" for k, w, s in found)
        wanted = ", ".join(f"{o['key']}[{o.get('width') or o.get('shape')}]" for o in expected)
        out.append(
            f"reads observations {shown}, but the learned insert builds {wanted} "
            "(retrain it on data collected by this version)"
        )
    b = segment.action_bounds
    for dim, field, value, unit in (
        (0, "action_bounds.translation", b.translation, "m"),
        (3, "action_bounds.rotation", b.rotation, "rad"),
        (2, "insert_force", segment.insert_force, "N"),
    ):
        key = "contact_force" if field == "insert_force" else "scale"
        trained = action[dim].get(key)
        if trained is not None and not _same(trained, value):
            per = " per tick" if unit != "N" else ""
            out.append(
                f"was trained with {field} {trained:g} {unit}{per}, but the task's critical "
                f"segment has {value:g}: its actions would mean {value / trained:.3g}x what "
                "it learned (collect and train for this task, or restore the value)"
            )
    rate = info.get("control_rate_hz")
    if period is not None and rate is not None and not _same(rate, 1.0 / period):
        out.append(
            f"was trained at {rate:g} Hz, but the robot ticks at {1.0 / period:g} Hz "
            "(each action is one tick's motion)"
        )
    return out


def _same(a: float, b: float) -> bool:
    return abs(a - b) <= 1e-9 * max(abs(a), abs(b))
