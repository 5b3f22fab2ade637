"""The `crux` entry point (`crux ...`, `python -m crux ...`).

The rendering backend is settled here, before `crux.cli` imports the simulator: MuJoCo
reads MUJOCO_GL only when it is first imported (sim/gl_backend.py)."""

from sim import gl_backend


def main() -> None:
    gl_backend.choose()
    from crux.cli import app

    app(prog_name="crux")


if __name__ == "__main__":
    main()
