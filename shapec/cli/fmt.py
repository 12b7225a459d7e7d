"""``shapec fmt``: print (or write) the canonical source of an organism file."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from shapec.cli.output import emit
from shapec.errors import OptionError


def fmt(
    file: Annotated[Path, typer.Argument(help="Organism source file (.org).")],
    out: Annotated[
        Path | None, typer.Option("--output", "-o", help="Write here (atomically), not stdout.")
    ] = None,
    write: Annotated[
        bool, typer.Option("--write", "-w", help="Rewrite FILE in place (atomically).")
    ] = False,
    check: Annotated[
        bool,
        typer.Option(
            "--check",
            help="Write nothing to stdout; exit 1 with a line on stderr if FILE is not canonical.",
        ),
    ] = False,
    force: Annotated[bool, typer.Option("--force", help="Overwrite an existing -o file.")] = False,
) -> None:
    """Print the canonical form of an organism file (comments kept; same IR).

    Example: shapec fmt examples/lizard.org -o lizard.org
    """
    # Imported here: the DSL parser (lark) is not needed for --version or --help.
    from shapec.dsl.format import format_source
    from shapec.dsl.parser import read_source
    from shapec.runs import atomic_write_text

    modes = [name for name, on in (("--check", check), ("--write", write), ("-o", out)) if on]
    if len(modes) > 1:  # one would silently win over the other
        raise OptionError(modes[1], f"give only one of --check, --write, -o (got {modes})")
    from shapec.shipped import resolve_file

    shipped = resolve_file(file, (".org",))
    if write and shipped != file:  # a shipped example's name, not a file here
        raise OptionError(
            "--write",
            f"{file} is a shipped example; copy it out first: shapec examples copy {file} .",
        )
    file = shipped
    text = read_source(file)
    canonical = format_source(text, str(file))
    if check:
        if canonical != text:
            typer.echo(f"{file}: not in canonical form (run: shapec fmt -w {file})", err=True)
            raise typer.Exit(1)
        return
    if write:
        if canonical != text:
            atomic_write_text(file, canonical, force=True)
    else:
        emit(canonical, out, force=force)


def register(app: typer.Typer) -> None:
    app.command("fmt")(fmt)
