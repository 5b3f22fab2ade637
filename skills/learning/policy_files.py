"""A policy's files checked without loading them: what a tree validator can afford.

`crux validate` must not import torch (seconds) to say that a tree names a policy that is
missing or damaged, so the sidecar (JSON) and the weights' sha256 are checked here with the
standard library only; `checkpoint.load_policy` runs the same check before loading.
"""

from __future__ import annotations

import hashlib
import json
from pathlib import Path
from typing import Any

FORMAT = "crux-policy-v1"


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
    try:
        info = json.loads(meta.read_text())
    except (json.JSONDecodeError, UnicodeDecodeError) as err:
        raise PolicyFileError(f"{meta}: not valid JSON ({err})") from None
    if not isinstance(info, dict) or info.get("format") != FORMAT:
        found = info.get("format") if isinstance(info, dict) else type(info).__name__
        raise PolicyFileError(f"{meta}: format {found!r}, expected {FORMAT!r}")
    if not weights.is_file():
        raise PolicyFileError(f"{weights}: no such file")
    expected = info.get("weights_sha256")  # always written; absent only in hand-made sidecars
    if expected is not None and sha256(weights) != expected:
        raise PolicyFileError(
            f"{weights}: sha256 differs from the one in {meta.name} (corrupted or replaced)"
        )
    return info
