"""The force-limited parallel gripper: grasp detection and a friction grasp that holds."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from sim.scenes.base import SceneConfig
from sim.sim_robot import SimRobot
from skills.robot import CartesianCommand, Pose

BOX_HALF = (0.015, 0.02, 0.025)  # m: 40 mm between the pads
BOX_XY = (0.5, 0.0)
TOP_DOWN = (np.pi, 0.0, 0.0)  # TCP z down, fingers closing along base y


class BoxScene:
    """A test-local scene: one 0.2 kg box standing on the table (Scene's duck type)."""

    name = "test_box"
    config = SceneConfig()  # no distractors, no mat: the cell adds no clutter

    def build(self, spec: mujoco.MjSpec) -> None:
        body = spec.worldbody.add_body(name="box", pos=[*BOX_XY, BOX_HALF[2]])
        body.add_freejoint(name="box_free")
        body.add_geom(
            type=mujoco.mjtGeom.mjGEOM_BOX,
            size=list(BOX_HALF),
            mass=0.2,
            friction=[0.8, 0.005, 0.0001],
            solref=[0.004, 1.0],
            rgba=[0.2, 0.6, 0.9, 1.0],
        )

    def reset(
        self, model: mujoco.MjModel, data: mujoco.MjData, rng: np.random.Generator, fixture: bool
    ) -> None:
        """The box stays where `build` put it (mj_resetData restores that)."""

    def object_pose(self, model: mujoco.MjModel, data: mujoco.MjData, name: str) -> Pose:
        body = data.body(name)
        return Pose(body.xpos.copy(), body.xquat.copy())


@pytest.fixture(scope="module")
def robot() -> SimRobot:
    return SimRobot(BoxScene(), seed=0)


def go(robot: SimRobot, xyz: tuple[float, float, float], seconds: float) -> None:
    robot.command(CartesianCommand(target=Pose.from_xyz_rpy(xyz, TOP_DOWN)))
    robot.run_for(seconds)


def grasp_box(robot: SimRobot) -> None:
    robot.reset()
    go(robot, (*BOX_XY, 0.15), 2.0)
    go(robot, (*BOX_XY, 2 * BOX_HALF[2] - 0.02), 1.5)  # pads 2 cm below the box top
    robot.gripper(0.0, 40.0)
    robot.run_for(1.0)


def test_closes_on_a_box_and_reports_grasping(robot: SimRobot) -> None:
    grasp_box(robot)
    s = robot.state()
    assert s.gripper_grasping
    assert s.gripper_width == pytest.approx(2 * BOX_HALF[1], abs=1e-3)


def test_closes_on_nothing_and_reports_not_grasping(robot: SimRobot) -> None:
    robot.reset()
    assert robot.state().gripper_width == pytest.approx(0.08, abs=1e-4)
    robot.gripper(0.0, 40.0)
    robot.run_for(1.0)
    s = robot.state()
    assert s.gripper_width < 1e-3
    assert not s.gripper_grasping


def test_not_grasping_while_the_fingers_still_move(robot: SimRobot) -> None:
    robot.reset()
    robot.gripper(0.0, 40.0)
    robot.step()
    s = robot.state()
    assert 0.01 < s.gripper_width < 0.079
    assert not s.gripper_grasping


def test_a_grasped_box_lifts_without_slipping(robot: SimRobot) -> None:
    grasp_box(robot)
    gt = robot.ground_truth

    def box_in_tcp() -> Pose:
        return robot.state().ee_pose.inv() @ gt.object_pose("box")

    before = box_in_tcp()
    go(robot, (*BOX_XY, 0.2), 2.0)
    assert gt.object_pose("box").p[2] > 0.15  # it came along
    slip, _ = box_in_tcp().distance(before)
    assert slip < 1e-3
    # carried 25 cm along the closing axis: the coupled fingers keep it centred in the hand
    go(robot, (BOX_XY[0], BOX_XY[1] - 0.25, 0.2), 1.5)
    assert abs((box_in_tcp().p - before.p)[1]) < 0.2e-3
    robot.gripper(0.08, 40.0)  # and lets go again
    robot.run_for(1.0)
    assert gt.object_pose("box").p[2] < 2 * BOX_HALF[2]  # fell back onto the table
    assert not robot.state().gripper_grasping
