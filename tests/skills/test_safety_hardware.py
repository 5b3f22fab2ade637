"""The envelope's bounds come from the FR3's published limits (`skills.hardware`): the
simulated arm carries the same joint limits, the force and torque bounds follow from its
Jacobian, no spec value switches a check off, and a variant may only tighten its task's."""

from __future__ import annotations

from typing import Any

import mujoco
import numpy as np
import pytest
import yaml
from project import ROOT
from pydantic import ValidationError

from sim.controller import ARM_JOINTS
from sim.sim_robot import SimRobot
from skills import hardware as hw
from skills.safety import SafetyLimits, loosened

INF, NAN = float("inf"), float("nan")


def test_the_simulated_arm_has_the_published_limits_and_they_bound_force_and_torque() -> None:
    robot = SimRobot(None, seed=0)  # home pose
    try:
        m, d = robot.model, robot.data
        joints = [m.joint(j) for j in ARM_JOINTS]
        np.testing.assert_allclose(m.jnt_range[[j.id for j in joints]], np.c_[hw.Q_MIN, hw.Q_MAX])
        np.testing.assert_allclose(m.jnt_actfrcrange[[j.id for j in joints], 1], hw.TAU_MAX)
        jp, jr = np.zeros((3, m.nv)), np.zeros((3, m.nv))
        mujoco.mj_jacSite(m, d, jp, jr, m.site("tcp").id)
        dofs = [j.dofadr[0] for j in joints]
        tau = np.asarray(hw.TAU_MAX)
        u = np.random.default_rng(0).normal(size=(100_000, 3))
        u /= np.linalg.norm(u, axis=1, keepdims=True)

        def strongest(jac: np.ndarray) -> float:
            """The largest |wrench| any direction reaches before a joint saturates."""
            load = np.abs(u @ jac[:, dofs])
            return float(np.max(np.min(tau / np.maximum(load, 1e-12), axis=1)))

        force, torque = strongest(jp), strongest(jr)
        assert hw.MAX_FORCE <= force < 1.05 * hw.MAX_FORCE  # 262 N
        assert hw.MAX_TORQUE <= torque < 1.05 * hw.MAX_TORQUE  # 20.7 Nm
    finally:
        robot.close()


@pytest.mark.parametrize(
    ("safety", "where"),
    [
        ({"max_stiffness": [INF, INF]}, ("max_stiffness", 0)),
        ({"max_stiffness": [5000.0, NAN]}, ("max_stiffness", 1)),
        ({"max_stiffness": [5001.0, 300.0]}, ("max_stiffness", 0)),
        (
            {"workspace": {"min": [-1e9, -1e9, -1e9], "max": [1e9, 1e9, 1e9]}},
            ("workspace", "min", 0),
        ),
        ({"workspace": {"max": [INF, 0.5, 0.8]}}, ("workspace", "max", 0)),
        ({"workspace": {"max": [0.85, 0.5, 1.2]}}, ("workspace", "max", 2)),  # above the reach
        ({"joint_margin": 0}, ("joint_margin",)),
        ({"joint_margin": 0.044}, ("joint_margin",)),  # under one period at 10 rad/s^2
        ({"watchdog_periods": 10_000}, ("watchdog_periods",)),
        ({"watchdog_periods": True}, ("watchdog_periods",)),
        ({"max_force": True}, ("max_force",)),
        ({"max_force": 261.0}, ("max_force",)),
        ({"max_torque": INF}, ("max_torque",)),
        ({"max_speed": 3.01}, ("max_speed",)),
        ({"max_angular_speed": 3.0}, ("max_angular_speed",)),  # the old default, above 2.5
        ({"max_accel": NAN}, ("max_accel",)),
    ],
)
def test_no_value_switches_a_check_off(safety: dict[str, Any], where: tuple) -> None:
    with pytest.raises(ValidationError) as err:
        SafetyLimits.model_validate(safety)
    assert where in [e["loc"] for e in err.value.errors()]


def test_the_defaults_and_the_shipped_tasks_are_within_the_hardware() -> None:
    SafetyLimits()
    for task in sorted(ROOT.glob("tasks/*/task.yaml")):
        SafetyLimits.model_validate(yaml.safe_load(task.read_text()).get("safety") or {})
    edge = {
        "max_force": hw.MAX_FORCE,
        "workspace": {"min": list(hw.WORKSPACE_MIN), "max": list(hw.WORKSPACE_MAX)},
        "joint_margin": hw.MIN_JOINT_MARGIN,
        "watchdog_periods": hw.MAX_WATCHDOG_PERIODS,
    }
    assert SafetyLimits.model_validate(edge).max_force == hw.MAX_FORCE  # the bounds are in


def test_a_variant_may_tighten_but_not_loosen_any_limit() -> None:
    task = SafetyLimits(max_force=60.0, joint_margin=0.05, workspace={"min": (0.2, -0.45, -0.01)})
    tighter = SafetyLimits(max_force=50.0, joint_margin=0.1, max_stiffness=(3000.0, 100.0),
                           workspace={"min": (0.3, -0.4, 0.0), "max": (0.7, 0.4, 0.6)})  # fmt: skip
    assert loosened(task, tighter) == []
    assert loosened(task, task) == []
    looser = SafetyLimits(max_force=100.0, max_torque=16.0, max_speed=1.5,
                          max_angular_speed=2.5, max_accel=6.0, watchdog_periods=15,
                          joint_margin=0.045, max_stiffness=(5000.0, 300.0),
                          workspace={"min": (0.1, -0.45, -0.01)})  # fmt: skip
    task = SafetyLimits(max_force=60.0, max_torque=10.0, max_speed=0.5, max_angular_speed=2.0,
                        max_accel=3.0, watchdog_periods=10, max_stiffness=(4000.0, 200.0),
                        workspace={"min": (0.2, -0.45, -0.01)})  # fmt: skip
    found = dict(loosened(task, looser))
    assert set(found) == {
        ("max_force",), ("max_torque",), ("max_speed",), ("max_angular_speed",), ("max_accel",),
        ("watchdog_periods",), ("joint_margin",), ("max_stiffness", 0), ("max_stiffness", 1),
        ("workspace", "min", 0),
    }  # fmt: skip
    assert found[("max_force",)] == "100 is above the task's 60"
