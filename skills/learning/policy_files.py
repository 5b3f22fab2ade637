"""A policy's files checked without loading them: what a tree validator can afford.

`crux validate` must not import torch (seconds) to say that a tree names a policy that is
missing or damaged, so the files are checked here with the standard library and pydantic
only; `checkpoint.load_policy` runs the same check before loading. Checked: the sidecar is
bounded JSON with every field loading needs (`state_dim`, `act_dim`, a valid `config`); the
safetensors header is bounded, parses, and its tensors lie inside the file; the tensors that
carry the sidecar's dimensions (state statistics, actor outputs, critic count and width) have
them; the weights' sha256 matches; the interface in the safetensors metadata (what the policy
reads and commands, `INTERFACE_KEYS`) is the sidecar's. Loading checks the remaining shapes
(`load_state_dict`).
Messages name the file and the fault, never the file's content.
"""

from __future__ import annotations

import hashlib
import json
import math
import struct
from pathlib import Path
from typing import Any

from pydantic import ValidationError

from skills.learning.config import TrainConfig

FORMAT = "crux-policy-v1"
MAX_SIDECAR_BYTES = 1 << 20  # a sidecar is a few kB
MAX_HEADER_BYTES = 1 << 20  # a policy's safetensors header is ~4 kB (safetensors allows 100 MB)
INTERFACE_KEYS = ("wrist_crop", "control_rate_hz", "observation", "action")  # interface.py
DTYPE_BYTES = {"F64": 8, "F32": 4, "F16": 2, "BF16": 2, "I64": 8, "I32": 4, "I16": 2, "I8": 1,
               "U8": 1, "BOOL": 1}  # fmt: skip


class PolicyFileError(RuntimeError):
    """A policy file that cannot be trusted (missing, corrupted, truncated, mismatched)."""


def paths(stem: Path | str) -> tuple[Path, Path]:
    """policies/NAME -> (policies/NAME.safetensors, policies/NAME.json)."""
    s = Path(stem)
    if s.suffix in (".safetensors", ".json"):
        s = s.with_suffix("")
    return s.with_suffix(".safetensors"), s.with_suffix(".json")


def sha256(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def read_sidecar(stem: Path | str) -> dict[str, Any]:
    """The sidecar of an intact policy; PolicyFileError naming the file and what is wrong."""
    weights, meta = paths(stem)
    if not meta.is_file():
        raise PolicyFileError(f"{meta}: no sidecar beside {weights.name} (train it: crux train)")
    if meta.stat().st_size > MAX_SIDECAR_BYTES:
        raise PolicyFileError(f"{meta}: {meta.stat().st_size} bytes, not a policy sidecar")
    try:
        info = json.loads(meta.read_text())
    except (json.JSONDecodeError, UnicodeDecodeError) as err:
        raise PolicyFileError(f"{meta}: not valid JSON ({err})") from None
    if not isinstance(info, dict) or info.get("format") != FORMAT:
        found = info.get("format") if isinstance(info, dict) else type(info).__name__
        raise PolicyFileError(f"{meta}: format {found!r}, expected {FORMAT!r}")
    config = _sidecar_config(info, meta)
    if not weights.is_file():
        raise PolicyFileError(f"{weights}: no such file")
    expected = info.get("weights_sha256")  # always written; absent only in hand-made sidecars
    if expected is not None and sha256(weights) != expected:
        raise PolicyFileError(
            f"{weights}: sha256 differs from the one in {meta.name} (corrupted or replaced)"
        )
    tensors, metadata = _header(weights)
    _check_shapes(tensors, info, config, weights, meta)  # hand-made or re-hashed
    stored = metadata.get("interface")
    if stored is not None and stored != interface_metadata(info)["interface"]:
        raise PolicyFileError(
            f"{weights}: its metadata describes other observations, actions or crop than "
            f"{meta.name} (one of them was edited: retrain, or restore both)"
        )
    return info


def interface_metadata(info: dict[str, Any]) -> dict[str, str]:
    """The safetensors metadata of a policy with sidecar `info`: its format and interface
    (`INTERFACE_KEYS`, as one canonical JSON string: metadata values are strings)."""
    interface = {k: info.get(k) for k in INTERFACE_KEYS}
    return {"format": FORMAT, "interface": json.dumps(interface, sort_keys=True)}


def _sidecar_config(info: dict[str, Any], meta: Path) -> TrainConfig:
    """The sidecar's training config, after its dimensions are checked to be there."""
    for key in ("state_dim", "act_dim"):
        value = info.get(key)
        if key not in info:
            raise PolicyFileError(f"{meta}: no '{key}' (a damaged or hand-made sidecar)")
        if not (isinstance(value, int) and not isinstance(value, bool) and value > 0):
            raise PolicyFileError(f"{meta}: '{key}' must be a positive integer")
    if not isinstance(info.get("config"), dict):
        raise PolicyFileError(f"{meta}: no 'config' mapping (the training config)")
    try:
        return TrainConfig(**info["config"])
    except ValidationError as err:
        first = err.errors(include_url=False)[0]
        where = ".".join(str(p) for p in first["loc"])
        more = f" (and {err.error_count() - 1} more)" if err.error_count() > 1 else ""
        raise PolicyFileError(f"{meta}: config.{where}: {first['msg']}{more}") from None


def _header(weights: Path) -> tuple[dict[str, Any], dict[str, Any]]:
    """The safetensors header's tensor entries, checked to describe data inside the file,
    and its metadata (a mapping, {} when there is none)."""
    size = weights.stat().st_size
    with weights.open("rb") as f:
        head = f.read(8)
        if len(head) < 8:
            raise PolicyFileError(f"{weights}: {size} bytes, too short for a safetensors file")
        (length,) = struct.unpack("<Q", head)
        if length > MAX_HEADER_BYTES or 8 + length > size:
            raise PolicyFileError(
                f"{weights}: header of {length} bytes (the file has {size}; at most "
                f"{MAX_HEADER_BYTES} allowed): not a policy's safetensors file"
            )
        raw = f.read(length)
    try:
        header = json.loads(raw)
    except (json.JSONDecodeError, UnicodeDecodeError):
        raise PolicyFileError(f"{weights}: the safetensors header is not valid JSON") from None
    if not isinstance(header, dict):
        raise PolicyFileError(f"{weights}: the safetensors header is not a mapping")
    data = size - 8 - length
    tensors = {k: v for k, v in header.items() if k != "__metadata__"}
    for name, entry in tensors.items():
        if not (
            isinstance(entry, dict)
            and entry.get("dtype") in DTYPE_BYTES
            and isinstance(shape := entry.get("shape"), list)
            and all(isinstance(d, int) and d >= 0 for d in shape)
            and isinstance(offsets := entry.get("data_offsets"), list)
            and len(offsets) == 2
            and all(isinstance(o, int) for o in offsets)
            and 0 <= offsets[0] <= offsets[1]
        ):
            raise PolicyFileError(f"{weights}: tensor '{_cut(name)}' is described wrongly")
        if offsets[1] > data:
            raise PolicyFileError(f"{weights}: tensor '{_cut(name)}' runs past the end (truncated)")
        if offsets[1] - offsets[0] != math.prod(shape) * DTYPE_BYTES[entry["dtype"]]:
            raise PolicyFileError(f"{weights}: tensor '{_cut(name)}' has the wrong byte count")
    metadata = header.get("__metadata__") or {}
    if not isinstance(metadata, dict):
        raise PolicyFileError(f"{weights}: the safetensors metadata is not a mapping")
    return tensors, metadata


def _check_shapes(
    tensors: dict[str, Any], info: dict[str, Any], config: TrainConfig, weights: Path, meta: Path
) -> None:
    """The tensors that carry the sidecar's dimensions must have them."""
    s, a, h, n = info["state_dim"], info["act_dim"], config.hidden, config.n_critics
    expected = {
        "state_mean": [s],
        "state_std": [s],
        "actor.mean.weight": [a, h],
        "actor.mean.bias": [a],
        "actor.log_std.bias": [a],
        "actor.trunk.2.weight": [h, h],
        "critics.weights.2": [n, h, 1],
        "target_critics.weights.2": [n, h, 1],
    }
    for name, shape in expected.items():
        if name not in tensors:
            raise PolicyFileError(f"{weights}: no tensor '{name}' (not a policy of this format)")
        if tensors[name]["shape"] != shape:
            raise PolicyFileError(
                f"{weights}: tensor '{name}' has shape {tensors[name]['shape']}, but "
                f"{meta.name} implies {shape} (state_dim {s}, act_dim {a}, hidden {h}, "
                f"n_critics {n})"
            )


def _cut(text: str) -> str:
    return text if len(text) <= 60 else text[:57] + "..."
