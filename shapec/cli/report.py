"""``shapec report RESULTS``: a markdown report of one or more sweeps, with PNG figures."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer


def report(
    results: Annotated[
        Path, typer.Argument(help="A sweep folder, its results.csv, or a folder of sweeps.")
    ],
    out: Annotated[
        Path | None,
        typer.Option("--out", help="Folder for report.md and figures/ (default: beside RESULTS)."),
    ] = None,
) -> None:
    """Write report.md: each preset's table with the thesis' numbers beside ours, and figures.

    Example: shapec report runs/sweeps/dam-starts
    """
    from shapec.experiments.report import write_report

    typer.echo(f"report: {write_report(results, out)}")


def register(app: typer.Typer) -> None:
    app.command("report")(report)
