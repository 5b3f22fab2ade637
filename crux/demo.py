"""The demonstration recording behind `crux demo record`: the stand-in for kinesthetic
teaching in simulation.

One scripted ground-truth run (`sim.scripted`, fixture mode: the one place where scripted
ground-truth motion is allowed) is recorded as the EE trajectory, gripper events, F/T
wrenches and object poses (`demo/trajectory.npz`, `demo/events.json`); the waypoints relative
to the objects are derived from it (`demo/waypoints.yaml`, where the task spec finds them) and
the scene's object meshes are exported to `meshes/<object>.stl` for pose estimation.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from crux.task import WAYPOINTS_FILE
from skills.robot import Pose, Robot
from skills.robot_wrapper import RobotWrapper
from skills.task_spec import TaskSpec


@dataclass
class GripperEvent:
    time: float
    phase: str
    width: float
    force: float


class RecordingRobot(RobotWrapper):
    """A Robot that passes everything through and remembers the gripper commands."""

    def __init__(self, inner: Robot) -> None:
        super().__init__(inner)
        self.phase = ""
        self.events: list[GripperEvent] = []

    def gripper(self, width: float, force: float) -> None:
        self.events.append(GripperEvent(self.inner.state().time, self.phase, width, force))
        self.inner.gripper(width, force)


def _waypoint(frame: str, pose: Pose) -> dict[str, Any]:
    return {
        "frame": frame,
        "p": [round(float(v), 6) for v in pose.p],
        "q": [round(float(v), 6) for v in pose.q],
    }


def record(task_dir: Path, spec: TaskSpec) -> dict[str, Any]:
    """Run the scripted demonstration and write demo/ and meshes/; returns the summary."""
    from sim.scenes import make_scene  # the simulator: only here and in the sim runner
    from sim.scripted import ScriptedInsertion
    from sim.sim_robot import SimRobot

    assert spec.scene is not None
    scene = make_scene(spec.scene.name, **spec.scene.config)
    sim = SimRobot(scene, seed=0, fixture=True)
    truth = sim.ground_truth
    pick, target = spec.demonstration.pick_object, spec.demonstration.target_object
    robot = RecordingRobot(sim)
    script = ScriptedInsertion(robot, truth)
    rows: dict[str, list[Any]] = {k: [] for k in ("t", "ee", "width", "wrench", "phase", "obj")}
    phases: list[str] = []
    marks: dict[str, tuple[Pose, Pose, Pose]] = {}  # phase -> (tcp, pick, target) at its end
    grasp_at: tuple[Pose, Pose] | None = None
    for phase in script.steps():
        robot.phase = phase
        if phase not in phases:
            phases.append(phase)
        s = sim.state()
        poses = [truth.object_pose(n) for n in (pick, target)]
        if grasp_at is None and robot.events and robot.events[-1].width == 0.0:
            grasp_at = (s.ee_pose, poses[0])  # TCP and part when the fingers were told to close
        rows["t"].append(s.time)
        rows["ee"].append(np.r_[s.ee_pose.p, s.ee_pose.q])
        rows["width"].append(s.gripper_width)
        rows["wrench"].append(s.wrench)
        rows["phase"].append(phases.index(phase))
        rows["obj"].append([np.r_[p.p, p.q] for p in poses])
        marks[phase] = (s.ee_pose, poses[0], poses[1])
    outcome = script.outcome()
    sim.close()
    if grasp_at is None or not outcome.success:
        raise RuntimeError(f"the scripted demonstration failed: {outcome}")
    demo = Path(spec.demonstration.dir)
    demo.mkdir(parents=True, exist_ok=True)
    phase_idx = np.array(rows["phase"])
    wrench = np.array(rows["wrench"])
    pressing = phase_idx == phases.index("insert")
    peak_force = float(np.max(-wrench[pressing, 2]))
    press_force = script.config.press_force or scene.config.press_force
    np.savez_compressed(
        demo / "trajectory.npz",
        time=np.array(rows["t"]),
        ee_pose=np.array(rows["ee"]),  # (T, 7) p, q (w x y z), base frame
        gripper_width=np.array(rows["width"]),
        wrench=wrench,  # (T, 6) tared F/T, base frame
        phase=phase_idx,  # index into events.json "phases"
        object_pose=np.array(rows["obj"]),  # (T, 2, 7) pick and target object
    )
    tcp, obj = grasp_at
    grasp = obj.inv() @ tcp
    up = Pose(np.array([0.0, 0.0, script.config.approach_height]))
    _, held_pre, target_pre = marks["transport"]
    # Seated: where the part rests after release (the last insert step can catch the snap).
    _, held_in, target_in = marks["release"]
    preinsert = target_pre.inv() @ held_pre
    waypoints = {
        "pregrasp": _waypoint(pick, up @ grasp),
        "grasp": _waypoint(pick, grasp),
        "preinsert": _waypoint(target, preinsert),
        # Orientation as carried (opening the fingers tilts the seated part by ~1 degree).
        "insert": _waypoint(target, Pose((target_in.inv() @ held_in).p, preinsert.q)),
    }
    header = (
        f"# Written by `crux demo record {spec.task}` from demo/trajectory.npz; do not edit.\n"
        "# pregrasp/grasp: TCP in the pick object's frame; preinsert/insert: the held object\n"
        "# in the target object's frame (m, quaternion w x y z).\n"
    )
    text = yaml.safe_dump(waypoints, sort_keys=False, default_flow_style=None)
    (demo / WAYPOINTS_FILE).write_text(header + text)
    summary = {
        "task": spec.task,
        "seed": 0,
        "fixture": True,
        "phases": phases,
        "gripper_events": [e.__dict__ for e in robot.events],
        "press_force": press_force,  # N, the force-mode set-point of the insert phase
        "peak_press_force": round(peak_force, 2),  # N, the most the F/T read while pressing
        "outcome": outcome.__dict__,
        "steps": len(rows["t"]),
        "objects": [pick, target],
    }
    (demo / "events.json").write_text(json.dumps(summary, indent=2) + "\n")
    meshes = task_dir / "meshes"
    meshes.mkdir(exist_ok=True)
    for name, obj_spec in spec.objects.items():
        scene.object_mesh(name).export(obj_spec.mesh)
    return summary
