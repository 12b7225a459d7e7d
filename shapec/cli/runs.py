"""``shapec runs clean``: find and remove the run folders a killed or failed run left behind.

A run folder is complete once its ``summary.json`` exists (written last, shapec.runs); a folder
``shapec form`` made that has none, and that no running ``shapec form`` still holds, is
incomplete. Only folders named and filled like a run's are ever touched.
"""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

runs_app = typer.Typer(
    name="runs",
    help="Run folders: find and remove incomplete ones.\n\nExample: shapec runs clean --dry-run",
    no_args_is_help=True,
)


@runs_app.command("clean")
def clean(
    folder: Annotated[
        Path, typer.Argument(help="The folder holding the run folders.")
    ] = Path("runs"),
    dry_run: Annotated[
        bool, typer.Option("--dry-run", help="Only list the incomplete run folders.")
    ] = False,
) -> None:
    """Remove the incomplete run folders in FOLDER (no summary.json: a run killed, or one
    whose writing failed), listing each.

    Example: shapec runs clean runs --dry-run
    """
    from shapec.errors import OptionError
    from shapec.runs import SUMMARY, incomplete_runs, remove_run

    if not folder.is_dir():
        raise OptionError("FOLDER", f"{folder} is not a folder")
    stale = incomplete_runs(folder)
    for path in stale:
        if dry_run:
            typer.echo(f"incomplete: {path} (no {SUMMARY})")
        elif remove_run(path):
            typer.echo(f"removed {path} (no {SUMMARY})")
    if not stale:
        typer.echo(f"no incomplete run folders in {folder}")


def register(app: typer.Typer) -> None:
    app.add_typer(runs_app)
