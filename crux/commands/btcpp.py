"""`crux export bt-xml TREE --task T [-o FILE]` and `crux import bt-xml FILE [-o TREE.yaml]`:
BehaviorTree.CPP 4 XML for BT.CPP and Groot2, and back (docs/trees.md, "BehaviorTree.CPP
and Groot2")."""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Annotated

import typer

from crux.commands.loading import EXIT_INVALID, ParamOption, TaskOption, VariantOption, load, report

export_app = typer.Typer(no_args_is_help=True, help="Write a tree in another tool's format.")
import_app = typer.Typer(no_args_is_help=True, help="Read a tree from another tool's format.")


@export_app.command("bt-xml")
def export_bt_xml(
    tree: Annotated[Path, typer.Argument(help="tree file")],
    task: TaskOption = None,
    output: Annotated[Path | None, typer.Option("--output", "-o", help="write here")] = None,
    variant: VariantOption = None,
    param: ParamOption = None,
) -> None:
    """BehaviorTree.CPP 4 XML of the tree (validated first), with a TreeNodesModel of every
    leaf so that Groot2 opens and edits it."""
    from behaviours.registry import load_registry
    from crux.btcpp.export import NotExportable, export_tree

    try:
        text = export_tree(load(tree, task, param, variant=variant), load_registry())
    except NotExportable as err:
        typer.echo(f"{tree}: {err}", err=True)
        raise typer.Exit(EXIT_INVALID) from None
    if output is None:
        sys.stdout.write(text)
        return
    output.parent.mkdir(parents=True, exist_ok=True)
    output.write_text(text, encoding="utf-8")
    typer.echo(f"wrote {output}", err=True)


@import_app.command("bt-xml")
def import_bt_xml(
    file: Annotated[Path, typer.Argument(help="BehaviorTree.CPP 4 XML file")],
    output: Annotated[
        Path | None, typer.Option("--output", "-o", help="tree file [default: FILE.yaml]")
    ] = None,
    main: Annotated[str | None, typer.Option(help="the tree to import, by its ID")] = None,
    force: Annotated[bool, typer.Option(help="overwrite files that exist")] = False,
) -> None:
    """A tree file (and one per subtree, beside it) from BT.CPP XML; every node that does
    not map is reported at its file:line:col (exit 2, nothing written)."""
    from behaviours.registry import load_registry
    from crux.btcpp.import_ import import_file

    out = output if output is not None else file.with_suffix(".yaml")
    done = import_file(file, load_registry(), out.name, main)
    if done.problems:
        report(done.problems)
        raise typer.Exit(EXIT_INVALID)
    targets = {out.parent / rel: text for rel, text in done.files.items()}
    there = [str(p) for p in targets if p.exists()]
    if there and not force:
        typer.echo(f"would overwrite {', '.join(there)}: give --force", err=True)
        raise typer.Exit(EXIT_INVALID)
    for path, text in targets.items():
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text, encoding="utf-8")
        typer.echo(f"wrote {path}", err=True)
