"""``shapec check``: validate many organism files, one line each; exit 0 only if all pass."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from shapec.errors import ShapecError


def check_line(path: Path, shown: Path | None = None) -> tuple[bool, str]:
    """(passed, the one line to print) for one file; ``shown`` is the name the user typed."""
    from shapec.compiler.load import compile_file  # lark: not needed for --version or --help

    try:
        org = compile_file(path)
    except ShapecError as err:
        return False, err.render().splitlines()[0]
    return True, f"{shown or path}: ok ({len(org.modules):,} modules)"


def check(
    files: Annotated[list[Path], typer.Argument(help="Organism source files (.org).")],
) -> None:
    """Check organism files: one line per file, exit status 1 if any fails.

    Example: shapec check examples/*.org
    """
    from shapec.shipped import resolve_file

    failed = 0
    for path in files:
        ok, line = check_line(resolve_file(path, (".org",)), path)
        failed += not ok
        typer.echo(line)
    if failed:
        raise typer.Exit(1)


def register(app: typer.Typer) -> None:
    app.command("check")(check)
