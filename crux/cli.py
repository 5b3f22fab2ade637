"""The `crux` command line: tree commands here, other areas' sub-apps mounted by name."""

import typer

from crux.commands import data, demo, perception, robot, sim, trace
from crux.commands.btcpp import export_app, import_app
from crux.commands.collect import collect_command
from crux.commands.diff import diff
from crux.commands.distil import distil_command
from crux.commands.eval import eval_command
from crux.commands.leaves import leaves
from crux.commands.run import run
from crux.commands.schema import schema
from crux.commands.show import show
from crux.commands.sweep import sweep_command
from crux.commands.train import train_command
from crux.commands.validate import validate
from crux.commands.view import view

app = typer.Typer(no_args_is_help=True, add_completion=False, help=__doc__)
app.command()(validate)
app.command()(run)
app.command()(show)
app.command()(schema)
app.command()(leaves)
app.command()(diff)
app.command()(view)
app.command(name="eval")(eval_command)
app.add_typer(sim.app, name="sim")
app.add_typer(perception.app, name="perception")
app.add_typer(demo.app, name="demo")
app.add_typer(robot.app, name="robot")
app.add_typer(robot.calibrate_app, name="calibrate")
app.add_typer(trace.app, name="trace")
app.command(name="collect")(collect_command)
app.add_typer(data.app, name="data")
app.command(name="train")(train_command)
app.command(name="distil")(distil_command)
app.command(name="sweep")(sweep_command)
app.add_typer(export_app, name="export")
app.add_typer(import_app, name="import")


@app.callback()
def main() -> None:
    """Crux: behaviour-tree task executive for contact-rich manipulation."""
