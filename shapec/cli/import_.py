"""``shapec import``: an ASCII bitmap of ``#`` cells -> organism source."""

from __future__ import annotations

import re
from pathlib import Path
from typing import Annotated

import typer

from shapec.cli.output import emit
from shapec.errors import OptionError


def import_cmd(
    bitmap: Annotated[
        Path, typer.Argument(help="Text file: '#' a module, '@' the seed (optional), '.' empty.")
    ],
    out: Annotated[
        Path | None, typer.Option("--output", "-o", help="Write here (atomically), not stdout.")
    ] = None,
    name: Annotated[
        str | None, typer.Option("--name", help="Organism name (default: from the file name).")
    ] = None,
    force: Annotated[bool, typer.Option("--force", help="Overwrite an existing -o file.")] = False,
) -> None:
    """Turn a drawing into organism source: a central seed and a breadth-first tree.

    Example: shapec import examples/gear.txt -o gear.org
    """
    # Imported here: the DSL parser (lark) is not needed for --version or --help.
    from shapec.dsl.bitmap import import_bitmap
    from shapec.dsl.check import KEYWORDS
    from shapec.dsl.parser import read_source

    if name is not None and (not re.fullmatch(r"[A-Za-z_][A-Za-z0-9_]*", name) or name in KEYWORDS):
        raise OptionError(
            "--name", f"{name!r} is not an organism name (letters, digits, '_'; not a keyword)"
        )
    from shapec.shipped import resolve_file

    bitmap = resolve_file(bitmap, (".txt",))
    source = import_bitmap(read_source(bitmap), bitmap, name)
    emit(source, out, force=force)


def register(app: typer.Typer) -> None:
    app.command("import")(import_cmd)
