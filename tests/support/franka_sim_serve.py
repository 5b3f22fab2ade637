"""`run-franka-sim-server --physics mujoco`, bound to loopback: run by the franka-sim venv's
python (`make franka-sim`, tests/support/franka_sim.py), never imported by the project.

franka-sim's own entry point binds every interface and has no option to say otherwise; a
simulated robot for tests and a bench needs none but 127.0.0.1. Everything else is the entry
point's: its arguments (`--physics mujoco` is its default), its model (`$FR3_MJCF`), its
ordered shutdown on SIGINT.
"""

import logging
import os
import sys

from franka_sim import FrankaSimServer
from franka_sim import run_server as cli

HOST = "127.0.0.1"


def main() -> None:
    mjcf = os.environ.get("FR3_MJCF", "")
    if not os.path.isfile(mjcf):  # franka-sim would git-clone a model: nothing downloads here
        sys.exit(
            f"franka_sim_serve: FR3_MJCF={mjcf!r} is no file; run `make franka-sim`, which "
            "writes the cell's FR3 model (python -m sim.franka_sim_model FILE) and sets it"
        )
    logging.basicConfig(
        level=logging.INFO, format="%(asctime)s %(levelname)s %(name)s: %(message)s"
    )
    args = cli.build_parser().parse_args(["--physics", "mujoco", *sys.argv[1:]])
    cli.validate_args(args)
    server = FrankaSimServer(
        host=HOST,
        port=args.port,
        urdf_path=args.urdf,
        enable_gripper=not args.no_gripper,
        gripper_physics=args.gripper_physics,
        gripper_object_width=cli.gripper_object_width_setting(args),
        physics=args.physics,
        enforce_comm_constraints=cli.comm_constraints_setting(args),
        enforce_motion_limits=cli.motion_limits_setting(args),
        joint_discontinuity_scale=args.joint_discontinuity_scale,
    )
    print(f"franka-sim on {HOST}:{args.port} (robot), {HOST}:1338 (gripper)", flush=True)
    try:
        server.start()
    except KeyboardInterrupt:
        pass
    finally:
        cli._shutdown(server)


if __name__ == "__main__":
    main()
