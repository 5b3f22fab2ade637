"""Policies on disk: safetensors weights + a JSON sidecar (config, dims, dataset hash, commit,
command, metrics, the weights' sha256, what the policy reads and commands: `interface.py`),
the latter also in the weights' own metadata, so the file alone says how to drive it. Never
pickle: loading a file cannot run code, and a corrupted or truncated file is refused with a
message that says which file and why."""

from __future__ import annotations

import json
import os
import subprocess
from pathlib import Path
from typing import Any

import torch
from safetensors import SafetensorError
from safetensors.torch import load_file, save_file

from skills.learning.agent import Agent
from skills.learning.config import TrainConfig
from skills.learning.policy_files import (
    FORMAT,
    PolicyFileError,
    interface_metadata,
    paths,
    read_sidecar,
    sha256,
)


def git_commit() -> str:
    """The source tree's commit (with '+dirty' when it has uncommitted changes), or 'unknown'."""
    root = Path(__file__).resolve().parents[2]
    try:
        head = subprocess.run(
            ["git", "rev-parse", "HEAD"], cwd=root, capture_output=True, text=True, check=True
        ).stdout.strip()
        dirty = subprocess.run(
            ["git", "status", "--porcelain", "--untracked-files=no"],
            cwd=root, capture_output=True, text=True, check=True,
        ).stdout.strip()  # fmt: skip
    except (OSError, subprocess.CalledProcessError):
        return "unknown"
    return head + ("+dirty" if dirty else "")


def save_tensors(
    tensors: dict[str, torch.Tensor], path: Path, metadata: dict[str, str] | None = None
) -> None:
    """Atomic write: a crash leaves the previous file, never half a new one."""
    tmp = path.with_suffix(path.suffix + ".tmp")
    save_file({k: v.detach().contiguous() for k, v in tensors.items()}, str(tmp), metadata)
    os.replace(tmp, path)


def load_tensors(path: Path) -> dict[str, torch.Tensor]:
    if not path.is_file():
        raise PolicyFileError(f"{path}: no such file")
    try:
        return load_file(str(path))
    except (SafetensorError, OSError, ValueError) as err:
        raise PolicyFileError(f"{path}: not a readable safetensors file ({err})") from None


# the sidecar keys save_policy writes from the agent and the weights (a copied sidecar drops them)
OWN_KEYS = ("format", "config", "state_dim", "act_dim", "weights_sha256")


def save_policy(agent: Agent, stem: Path | str, sidecar: dict[str, Any]) -> tuple[Path, Path]:
    """Weights (the agent's state dict, with the sidecar's interface as metadata) and the
    sidecar, which records their sha256."""
    weights, meta = paths(stem)
    weights.parent.mkdir(parents=True, exist_ok=True)
    save_tensors(agent.state_dict(), weights, interface_metadata(sidecar))
    info = {
        "format": FORMAT,
        "config": agent.config.model_dump(),
        "state_dim": int(agent.state_mean.shape[0]),
        "act_dim": int(agent.actor.mean.out_features),
        "weights_sha256": sha256(weights),
        **sidecar,
    }
    tmp = meta.with_suffix(".json.tmp")
    tmp.write_text(json.dumps(info, indent=1))
    os.replace(tmp, meta)
    return weights, meta


def load_policy(stem: Path | str) -> tuple[Agent, dict[str, Any]]:
    """(agent in eval mode, sidecar); PolicyFileError for anything that does not check out."""
    weights, _ = paths(stem)
    info = read_sidecar(stem)
    tensors = load_tensors(weights)
    agent = Agent(info["state_dim"], info["act_dim"], TrainConfig(**info["config"]))
    try:
        agent.load_state_dict(tensors)
    except RuntimeError as err:
        raise PolicyFileError(f"{weights}: does not match its sidecar's shapes ({err})") from None
    return agent.eval(), info
