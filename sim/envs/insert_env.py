"""Gymnasium env of a critical segment: insert the grasped object from just above its goal.

`reset` runs the scripted ground-truth routine (`sim.scripted`) to pick the object and carry
it above the goal with a random offset, the start of the critical segment. `step` takes the
paper's 4-DoF action (x, y, z, yaw velocities in [-1, 1], scaled to `max_speed` and
`max_yaw_rate`) at the robot's 15 Hz through the hybrid controller, with the command shape
the learned insert uses (`skills.insert_action`: `move_target`, `insert_command`): x, y and
yaw move the impedance target; z moves the target in free space and, once the F/T has felt contact
(|F_z| > `force_threshold`, latched for the episode), becomes a force axis pressing with
`insert_force * (1 - a_z) / 2` along -z (a_z = +1 floats, a_z = -1 presses fully).
Reward: `success_reward` when the TCP is within `success_epsilon` of the TCP goal (the TCP pose
that puts the grasped object at its goal, measured at the segment start), which terminates;
truncation after `max_steps`. The TCP criterion is the paper's; a brick that slips up in the
fingers while pressed can meet it half-pressed (seen: TCP 0.87 mm from its goal, brick 1.16 mm
proud), so `reward_source="ground_truth"` rewards the scene's own outcome instead. `info`
always carries the ground-truth outcome.

The segment's quantities have the task spec's critical-segment names and types
(`skills.critical_segment`); the env runs without a task, so it gives them defaults, or takes
a task's whole `segment` (a `CriticalSegment`: action bounds, forces, epsilon, max_steps,
press_speed). `crop` ({"px": side, "radius": m}, with a segment) makes the wrist observation
what a Crux dataset holds: the square of the wrist image showing a sphere of `radius` about the
safe-sphere centre in the target's frame, resized to px (`skills.explore.crop_region`), instead
of the whole 224 x 224 image. A dataset's env spec (`crux.minari_meta`) passes both, so
`recover_environment()` rebuilds the observation and action scaling its data came from.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any, Literal

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from pydantic import BaseModel, ConfigDict, Field, model_validator

from sim.scenes import make_scene
from sim.scripted import ScriptedConfig, ScriptedInsertion
from sim.sim_robot import SimRobot
from skills.critical_segment import (
    CriticalSegment,
    ForceThreshold,
    InsertForce,
    MaxSteps,
    SuccessEpsilon,
    renamed,
)
from skills.explore import crop_region
from skills.insert_action import insert_command, move_target
from skills.robot import Pose, RobotState

# Observation bounds: F/T in N / Nm (a real FR3 wrist sensor saturates well below), controller
# error in m / rad (the controller clips it to 0.1 m / 0.5 rad), TCP twist in m/s / rad/s.
FT_LIMIT = 500.0


class InsertEnvConfig(BaseModel):
    """Action scaling, start distribution, reward and limits of the segment (SI units)."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    max_speed: float = Field(0.02, gt=0.0, description="m/s at |a| = 1")
    max_yaw_rate: float = Field(0.2, gt=0.0, description="rad/s at |a| = 1")
    insert_force: InsertForce | None = Field(None, description="N; None: the scene's press_force")
    force_threshold: ForceThreshold = Field(3.0, description="N of |F_z| that latch force mode")
    start_offset: float = Field(0.004, ge=0.0, description="xy start offset, uniform in +-, m")
    start_yaw_offset: float = Field(0.05, ge=0.0, description="rad, uniform in +-")
    start_height: float = Field(0.004, ge=0.0, description="above first engagement, m")
    workspace: float = Field(0.015, gt=0.0, description="target kept within this xy box, m")
    max_steps: MaxSteps = 150
    success_reward: float = 10.0
    success_epsilon: SuccessEpsilon = 0.001
    success_yaw_epsilon: float = Field(0.05, gt=0.0, description="rad of yaw that count")
    reward_source: Literal["tcp", "ground_truth"] = Field(
        "tcp",
        description="tcp: the paper's ||s_t - (s_g + ds_grasp)|| <= success_epsilon (measurable "
        "on hardware); ground_truth: the scene's outcome (no reward for a slipped, half-pressed "
        "brick)",
    )
    fixture: bool = Field(True, description="fixed pick pose (data collection)")

    @model_validator(mode="before")
    @classmethod
    def _old_names(cls, data: Any) -> Any:
        return renamed(data, RENAMED, "InsertEnvConfig")


RENAMED = {
    "press_force": "insert_force",
    "contact_force": "force_threshold",
    "eps": "success_epsilon",
    "eps_yaw": "success_yaw_epsilon",
}


class InsertEnv(gym.Env):
    """The critical segment of a scene as a Gymnasium env (see module docstring)."""

    metadata = {"render_modes": ["rgb_array"], "render_fps": 15}

    def __init__(
        self,
        scene: str = "peg_in_hole",
        scene_config: dict[str, Any] | None = None,
        config: InsertEnvConfig | dict[str, Any] | None = None,
        render_mode: str | None = None,
        segment: CriticalSegment | Mapping[str, Any] | None = None,
        crop: Mapping[str, Any] | None = None,
    ) -> None:
        if render_mode not in (None, "rgb_array"):
            raise ValueError(f"render_mode {render_mode!r} is not one of {self.metadata}")
        self.render_mode = render_mode
        self.config = (
            config if isinstance(config, InsertEnvConfig) else InsertEnvConfig(**(config or {}))
        )
        self.scene = make_scene(scene, **(scene_config or {}))
        self.robot = SimRobot(self.scene, seed=0, fixture=self.config.fixture)
        self.segment = None if segment is None else CriticalSegment.model_validate(segment)
        self.press_speed: float | None = None
        if self.segment is not None:
            self.config = self._with_segment(self.segment)
            self.press_speed = self.segment.press_speed
        self.insert_force = self.config.insert_force or self.scene.config.press_force
        self.crop = None if crop is None else self._crop(crop)
        h, w = self.robot.config.wrist.height, self.robot.config.wrist.width
        if self.crop is not None:
            h = w = self.crop[0]
        self.observation_space = spaces.Dict(
            {
                "wrist": spaces.Box(0, 255, (h, w, 3), np.uint8),
                "ft": spaces.Box(-FT_LIMIT, FT_LIMIT, (6,), np.float32),
                "ctrl_error": spaces.Box(-1.0, 1.0, (6,), np.float32),
                "ee_velocity": spaces.Box(-10.0, 10.0, (6,), np.float32),
                "prev_action": spaces.Box(-1.0, 1.0, (4,), np.float32),
            }
        )
        self.action_space = spaces.Box(-1.0, 1.0, (4,), np.float32)
        self._prev = np.zeros(4, np.float32)
        self._steps = 0
        self._contact = False
        self._target = Pose()
        self._goal = Pose()
        self._region = np.zeros(3)  # world point the wrist crop is centred on

    def _with_segment(self, segment: CriticalSegment) -> InsertEnvConfig:
        """The config with the segment's quantities (per-step bounds at the robot's rate);
        `config` may not set them too: which one holds would be a guess."""
        period = self.robot.period
        values = {
            "max_speed": segment.action_bounds.translation / period,
            "max_yaw_rate": segment.action_bounds.rotation / period,
            "insert_force": segment.insert_force,
            "force_threshold": segment.force_threshold,
            "success_epsilon": segment.success_epsilon,
            "max_steps": segment.max_steps,
        }
        both = sorted(set(values) & self.config.model_fields_set)
        if both:
            raise ValueError(f"InsertEnv: {both} come from the segment; drop them from config")
        return self.config.model_copy(update=values)

    def _crop(self, crop: Mapping[str, Any]) -> tuple[int, float]:
        """(px, radius m) of the wrist crop; its centre is the safe sphere's."""
        if self.segment is None:
            raise ValueError("InsertEnv: crop needs the segment (its safe sphere is the centre)")
        if set(crop) != {"px", "radius"}:
            raise ValueError(f"InsertEnv: crop is {{'px': side, 'radius': m}}, not {dict(crop)}")
        px, radius = int(crop["px"]), float(crop["radius"])
        if not (8 <= px <= 448 and 0.0 < radius <= 0.2):
            raise ValueError(
                f"InsertEnv: crop px {px} not in 8..448 or radius {radius} m not in (0, 0.2]"
            )
        return px, radius

    def _wrist(self) -> np.ndarray:
        frame = self.robot.capture("wrist")
        if self.crop is None:
            return frame.rgb
        px, radius = self.crop
        return crop_region(frame, self._region, radius, px)

    def _obs(self, state: RobotState) -> dict[str, np.ndarray]:
        return {
            "wrist": self._wrist(),
            "ft": np.clip(state.wrench, -FT_LIMIT, FT_LIMIT).astype(np.float32),
            "ctrl_error": np.clip(state.ctrl_error, -1.0, 1.0).astype(np.float32),
            "ee_velocity": np.clip(state.ee_twist, -10.0, 10.0).astype(np.float32),
            "prev_action": self._prev.copy(),
        }

    def _info(self, state: RobotState) -> dict[str, Any]:
        outcome = self.robot.ground_truth.outcome()
        dist, _ = state.ee_pose.distance(self._goal)
        return {
            "tcp_goal_distance": dist,
            "in_contact": bool(self._contact),
            "is_success": self._success(state),
            "gt_success": outcome.success,
            "gt_partial": outcome.partial,
            "gt_depth_residual": outcome.depth_residual,
        }

    def _success(self, state: RobotState) -> bool:
        if self.config.reward_source == "ground_truth":
            return self.robot.ground_truth.outcome().success
        dist, _ = state.ee_pose.distance(self._goal)
        yaw = self.scene.yaw_error(state.ee_pose, self._goal)
        return bool(dist <= self.config.success_epsilon and yaw <= self.config.success_yaw_epsilon)

    @property
    def goal_tcp(self) -> Pose:
        """The TCP pose that puts the grasped object at its goal (s_g + ds_grasp)."""
        return self._goal

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
        super().reset(seed=seed)
        c = self.config
        rng = self.np_random
        self.robot.reset(int(rng.integers(2**31)))
        if self.segment is not None:  # the target does not move: its frame places the crop
            frame = self.robot.ground_truth.object_pose(self.scene.target_object)
            self._region = frame.apply(np.array(self.segment.safe_sphere.centre))
        script = ScriptedInsertion(
            self.robot, self.robot.ground_truth, ScriptedConfig(pre_insert_height=c.start_height)
        )
        for _ in script.pick():
            pass
        offset = np.r_[rng.uniform(-c.start_offset, c.start_offset, 2), 0.0]
        dyaw = float(rng.uniform(-c.start_yaw_offset, c.start_yaw_offset))
        for _ in script.to_segment_start(offset, dyaw):
            pass
        self._goal = script.insert_tcp()
        self._target = script.target
        self._prev = np.zeros(4, np.float32)
        self._steps = 0
        self._contact = False
        state = self.robot.state()
        return self._obs(state), self._info(state)

    def step(
        self, action: np.ndarray
    ) -> tuple[dict[str, np.ndarray], float, bool, bool, dict[str, Any]]:
        c = self.config
        a = np.clip(np.asarray(action, dtype=np.float32).reshape(4), -1.0, 1.0)
        state = self.robot.state()
        self._contact = self._contact or abs(state.wrench[2]) > c.force_threshold
        target = move_target(self._target, a, self._contact, c, self.robot.period)
        # Keep the target in a box around the goal: the segment is local by design.
        p, g = target.p.copy(), self._goal.p
        p[:2] = np.clip(p[:2], g[:2] - c.workspace, g[:2] + c.workspace)
        p[2] = np.clip(p[2], g[2] - 0.005, g[2] + self.scene.insertion_depth + 0.03)
        self._target = Pose(p, target.q)
        command = insert_command(
            self._target, a, self._contact, self.insert_force, self.press_speed
        )
        self.robot.command(command)
        self.robot.step()
        self._steps += 1
        self._prev = a
        state = self.robot.state()
        success = self._success(state)
        reward = c.success_reward if success else 0.0
        truncated = self._steps >= c.max_steps and not success
        return self._obs(state), reward, success, truncated, self._info(state)

    def render(self) -> np.ndarray | None:
        if self.render_mode == "rgb_array":
            return self.robot.capture("overview").rgb
        return None

    def close(self) -> None:
        self.robot.close()
