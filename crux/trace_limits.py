"""The thresholds the replay draws on its plots, recorded in the trace's `meta` when it opens.

A trace alone must say what its force and Q readings are judged against: the task file and a
policy's sidecar can change after the run, and the viewer reads no task or policy. Keys (each
absent when the run has none):

    contact_force_n   the task's critical_segment.force_threshold: |fz| above it is contact
    max_force_n       the safety envelope's max_force: |F| above it stops the robot
    q_thresholds      JSON {path: {reward, success, high, low}} per q_success node, in Q's
                      units (lambda * R, the policy's calibrated lambdas when it names one);
                      a node whose policy file cannot be read is left out (it fails, with
                      that reason, when it ticks)
"""

from __future__ import annotations

import json
from typing import Any

from behaviours.learned import QSuccessConfig
from crux.runner import Runner, preorder
from skills.learning.policy_files import PolicyFileError
from skills.safety import envelope_of


def limits(runner: Runner) -> dict[str, Any]:
    """The `meta` rows of the run's thresholds (see the module docstring)."""
    out: dict[str, Any] = {}
    segment = runner.context.task.get("critical_segment") or {}
    if "force_threshold" in segment:
        out["contact_force_n"] = float(segment["force_threshold"])
    envelope = envelope_of(runner.context.robot)
    if envelope is not None:
        out["max_force_n"] = envelope.limits.max_force
    q: dict[str, dict[str, float]] = {}
    for node in preorder(runner.tree.root):
        config = getattr(node, "config", None)
        if isinstance(config, QSuccessConfig):
            try:
                check = config.success_check()
            except PolicyFileError:  # the leaf fails with this reason when it starts
                continue
            r = check.reward
            q[runner.tree.info(node).path] = {
                "reward": r,
                "success": check.lambda_success * r,
                "high": check.lambda_high * r,
                "low": check.lambda_low * r,
            }
    if q:
        out["q_thresholds"] = json.dumps(q, sort_keys=True)
    return out
