"""`SimRobot`: the MuJoCo cell behind the `skills.robot.Robot` protocol.

One `step()` is one control period (1/15 s by default): 66-67 physics steps of 1 ms with the
Cartesian impedance / hybrid force controller computed between mj_step1 and mj_step2 of every
step, as a 1 kHz torque controller would be. The step count per period alternates so that
total simulated time stays exactly k * period.

Skills talk to it through the protocol methods only. `ground_truth`, `model` and `data` are the
simulator's insides: for the evaluator and the `oracle` perception adapter, never for a skill.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import TYPE_CHECKING

import mujoco
import numpy as np
from numpy.typing import NDArray

from control.impedance import N_ARM, ControllerConfig
from sim.cell import TIMESTEP, CameraConfig, build_model
from sim.controller import CartesianImpedanceController
from sim.looks import Looks, looks_seed
from sim.sensors import CameraRig, FTConfig, FTSensor
from skills.robot import CartesianCommand, Pose, RGBDFrame, RobotState

if TYPE_CHECKING:
    from sim.scenes.base import PlacementCheck, Scene

GRIPPER_MAX_WIDTH = 0.08  # m between the pads
GRIPPER_MAX_FORCE = 70.0  # N, Franka hand continuous grasp force
GRIPPER_KP = 5000.0  # N/m of width, the gripper servo gain in fr3.xml
# gripper_grasping: the fingers stopped this far short of the commanded width ...
GRASP_WIDTH_MARGIN = 0.002  # m
GRASP_STALL_SPEED = 0.005  # m/s  ... are (nearly) still ...
GRASP_FORCE_FRACTION = 0.5  # ... and squeeze with at least half the force they can give


@dataclass(frozen=True)
class SimRobotConfig:
    """Everything about the simulated cell that is not a command."""

    rate_hz: float = 15.0
    controller: ControllerConfig = field(default_factory=ControllerConfig)
    ft: FTConfig = field(default_factory=FTConfig)
    wrist: CameraConfig = field(default_factory=CameraConfig)
    overview: CameraConfig = field(default_factory=lambda: CameraConfig(320, 240, 50.0))
    settle_s: float = 0.3  # held still after reset, before the F/T tare
    arm_meshes: bool = True  # the Panda's where installed (sim/arm_meshes.py); False: capsules


class GroundTruth:
    """Simulator state for evaluation and the `oracle` adapter only; off-limits to skills."""

    def __init__(self, model: mujoco.MjModel, data: mujoco.MjData, scene: Scene | None) -> None:
        self.model, self.data, self.scene = model, data, scene

    def object_pose(self, name: str) -> Pose:
        if self.scene is None:
            raise LookupError("this cell has no scene, hence no objects")
        return self.scene.object_pose(self.model, self.data, name)

    def outcome(self) -> PlacementCheck:
        if self.scene is None:
            raise LookupError("this cell has no scene, hence no outcome")
        return self.scene.outcome(self.model, self.data)


class SimRobot:
    """Simulated FR3 + hand + wrist F/T + cameras in a scene (see module docstring)."""

    def __init__(
        self,
        scene: Scene | None = None,
        *,
        seed: int | None = None,
        fixture: bool = False,
        config: SimRobotConfig | None = None,
    ) -> None:
        self.config = config or SimRobotConfig()
        self.scene = scene
        self.fixture = fixture
        self._seed = seed
        cfg = self.config
        self.model = build_model(scene, cfg.wrist, cfg.overview, cfg.arm_meshes)
        self.data = mujoco.MjData(self.model)
        self.ground_truth = GroundTruth(self.model, self.data, scene)
        self._period = 1.0 / cfg.rate_hz
        self._controller = CartesianImpedanceController(self.model, self.data, cfg.controller)
        self._rng = np.random.default_rng(seed)
        self._ft = FTSensor(self.model, self.data, cfg.ft, self._rng)
        self._cameras = CameraRig(self.model, {"wrist": cfg.wrist, "overview": cfg.overview})
        # a look per reset, from its own stream: the scene's and the sensors' draws unchanged
        self._looks = None
        if scene is not None and scene.config.visual_randomisation is not None:
            self._looks = Looks(self.model, scene)
        self._looks_rng = np.random.default_rng(None if seed is None else looks_seed(seed))
        m = self.model
        self._gripper_act = m.actuator("fr3_gripper").id
        self._gripper_tendon = m.tendon("fr3_gripper_width").id
        self._finger_q = [m.joint(f"fr3_finger_joint{i}").qposadr[0] for i in (1, 2)]
        self._tcp = m.site("tcp").id
        self._synced = False
        self._state: RobotState | None = None
        self.reset(seed)

    # ---- Robot protocol --------------------------------------------------------------------
    @property
    def period(self) -> float:
        return self._period

    @property
    def cameras(self) -> tuple[str, ...]:
        return ("wrist", "overview")

    def reset(self, seed: int | None = None) -> None:
        """Home pose, gripper open, scene objects placed from `seed`, settled and tared."""
        m, d = self.model, self.data
        if seed is not None:
            self._rng = np.random.default_rng(seed)
            self._ft.rng = self._rng
            self._looks_rng = np.random.default_rng(looks_seed(seed))
        mujoco.mj_resetData(m, d)
        self._state = None
        d.qpos[:N_ARM] = self.config.controller.q_home
        self._steps_done = 0
        self._k = 0
        d.qpos[self._finger_q] = GRIPPER_MAX_WIDTH / 2
        d.act[m.actuator_actadr[self._gripper_act]] = GRIPPER_MAX_WIDTH
        self.gripper(GRIPPER_MAX_WIDTH, GRIPPER_MAX_FORCE)
        if self.scene is not None:
            self.scene.reset(m, d, self._rng, self.fixture)
        if self._looks is not None:
            self._cameras.upload_textures(self._looks.draw(self._looks_rng))
        mujoco.mj_forward(m, d)
        self._synced = True
        tcp = Pose.from_rotation(
            d.site_xmat[self._tcp].reshape(3, 3), d.site_xpos[self._tcp].copy()
        )
        self.command(CartesianCommand(target=tcp))
        self._ft.reset()
        self.run_for(self.config.settle_s)
        self._sync()
        self.command(CartesianCommand.hold(self.state()))
        self.tare()

    def state(self) -> RobotState:
        """The snapshot at the current instant; cached until physics, a command, the gripper
        or a tare changes it (the tree, the trace and the evaluator all read it per tick)."""
        if self._state is not None:
            return self._state
        self._sync()
        d = self.data
        twist = np.empty(6)
        mujoco.mj_objectVelocity(self.model, d, mujoco.mjtObj.mjOBJ_SITE, self._tcp, twist, 0)
        self._state = RobotState(
            time=float(d.time),
            q=d.qpos[:N_ARM].copy(),
            dq=d.qvel[:N_ARM].copy(),
            ee_pose=Pose.from_rotation(
                d.site_xmat[self._tcp].reshape(3, 3), d.site_xpos[self._tcp].copy()
            ),
            ee_twist=np.concatenate([twist[3:], twist[:3]]),
            wrench=self._ft.wrench(),
            gripper_width=self._gripper_width(),
            gripper_grasping=self._grasping(),
            ctrl_error=self._controller.error(),
        )
        return self._state

    def command(self, cmd: CartesianCommand) -> None:
        self._controller.set_command(cmd)
        self._state = None

    def gripper(self, width: float, force: float) -> None:
        """Servo the (coupled) fingers to `width`, each pushing with at most `force` (<= 70 N).

        The squeeze on an object is min(force, 5 kN/m x how far below the object's width the
        commanded width lies): command 0 (or >= 1.4 cm below the object) to grasp with the
        full `force`.
        """
        width = float(np.clip(width, 0.0, GRIPPER_MAX_WIDTH))
        force = float(np.clip(force, 0.0, GRIPPER_MAX_FORCE))
        m, d = self.model, self.data
        d.ctrl[self._gripper_act] = width
        m.actuator_forcerange[self._gripper_act] = (-force, force)
        self._gripper_target = width
        self._gripper_force = force
        self._closing = width < self._gripper_width()
        self._state = None

    def capture(self, camera: str) -> RGBDFrame:
        self._sync()
        frame = self._cameras.capture(self.data, camera)
        if self._looks is None:
            return frame
        return replace(frame, rgb=self._looks.post(camera, frame.rgb, self._looks_rng))

    def step(self) -> None:
        self._k += 1
        n = round(self._k * self._period / TIMESTEP) - self._steps_done
        self._steps_done += n
        self._physics(n)

    # ---- conveniences (not part of the protocol) -------------------------------------------
    def run_for(self, seconds: float) -> None:
        """Step whole control periods covering `seconds` of robot time."""
        for _ in range(max(1, round(seconds / self._period))):
            self.step()

    def tare(self) -> None:
        """Zero the F/T reading as it is now (free space, current payload)."""
        self._sync()
        self._ft.tare()
        self._state = None

    def close(self) -> None:
        """Free the rendering context."""
        self._cameras.close()

    # ---- torque mode: the stand-in plant for the FR3 (fr3/standin.py) ----------------------
    def release_controller(self) -> None:
        """From now on only `torque_step` drives the arm (gravity stays compensated, as the
        FR3 compensates its own); `reset` brings the cell's own law back."""
        self._controller.release()

    def torque_step(self, tau: NDArray) -> None:
        """One 1 ms physics step with joint torques `tau` (7,) on the arm's motors (clamped
        to their ctrlrange, the FR3's torque limits)."""
        m, d = self.model, self.data
        d.ctrl[self._controller.motors] = tau
        mujoco.mj_step(m, d)
        if self._ft.per_step:
            self._ft.sample()
        self._synced = False
        self._state = None

    # ---- internals -------------------------------------------------------------------------
    def _physics(self, n: int) -> None:
        m, d = self.model, self.data
        while n > 0:
            self._sync()
            k = min(n, self._controller.relinearise())
            if self._ft.per_step:
                for _ in range(k):
                    mujoco.mj_step(m, d)
                    self._ft.sample()
            else:
                mujoco.mj_step(m, d, k)
            self._synced = False
            self._state = None
            n -= k

    def _sync(self) -> None:
        """Bring derived quantities (kinematics, sensors) to the current qpos/qvel."""
        if not self._synced:
            mujoco.mj_forward(self.model, self.data)
            self._synced = True

    def _gripper_width(self) -> float:
        return float(self.data.ten_length[self._gripper_tendon])

    def _grasping(self) -> bool:
        if not self._closing:
            return False
        d = self.data
        width = self._gripper_width()
        gap = width - self._gripper_target
        if gap <= GRASP_WIDTH_MARGIN:
            return False
        if abs(d.ten_velocity[self._gripper_tendon]) > GRASP_STALL_SPEED:
            return False
        squeeze = abs(float(d.actuator_force[self._gripper_act]))
        can_give = min(self._gripper_force, GRIPPER_KP * gap)
        return squeeze >= GRASP_FORCE_FRACTION * can_give
