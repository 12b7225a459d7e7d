"""``shapec show``: a picture of an organism (PNG), for checking a shape before forming it."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from shapec.errors import OptionError


def show(
    file: Annotated[Path, typer.Argument(help="Organism source file (.org).")],
    out: Annotated[Path, typer.Option("-o", "--out", help="PNG file to write.")],
    force: Annotated[bool, typer.Option("--force", help="Overwrite an existing file.")] = False,
) -> None:
    """Draw an organism: squares, fronts, ids, the seed and the recruitment order.

    Example: shapec show examples/cross.org -o cross.png
    """
    from shapec.cli.output import write_file
    from shapec.compiler.load import compile_file
    from shapec.viz import organism_png

    if out.suffix.lower() != ".png":
        raise OptionError("-o", f"{out}: only PNG output is supported (name it *.png)")
    from shapec.shipped import resolve_file

    org = compile_file(resolve_file(file, (".org",)))
    write_file(out, organism_png(org), force=force, detail=f"{len(org)} modules")


def register(app: typer.Typer) -> None:
    app.command("show")(show)
