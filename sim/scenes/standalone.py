"""A scene alone on a table plane, with the cell's physics options and no robot.

For tests of the objects themselves (clutch, separation force, outcomes) and for quick
inspection; the full cell with the arm is `sim/cell.py`.
"""

from __future__ import annotations

import mujoco

from sim.scenes.base import Scene
from sim.scenes.clutter import add_clutter


def standalone_model(scene: Scene) -> tuple[mujoco.MjModel, mujoco.MjData]:
    """Compile `scene` on a table plane at z = 0 (1 ms, implicitfast, elliptic, noslip 3)."""
    spec = mujoco.MjSpec()
    opt = spec.option
    opt.timestep = 0.001
    opt.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    opt.cone = mujoco.mjtCone.mjCONE_ELLIPTIC
    opt.impratio = 10.0
    opt.noslip_iterations = 3
    spec.worldbody.add_geom(
        name="table", type=mujoco.mjtGeom.mjGEOM_PLANE, size=[1.0, 1.0, 0.01], rgba=[0.7] * 3 + [1]
    )
    spec.worldbody.add_light(pos=[0.5, 0.0, 1.5], dir=[0, 0, -1])
    scene.build(spec)
    add_clutter(scene, spec)
    model = spec.compile()
    return model, mujoco.MjData(model)
