"""``shapec compile``: an organism's IR, DAM plans, symbol sequence and goal cluster."""

from __future__ import annotations

from enum import StrEnum
from pathlib import Path
from typing import Annotated

import typer

from shapec.cli.check import ORDER_HELP, Order
from shapec.cli.output import emit


class Format(StrEnum):
    text = "text"
    json = "json"


def compile_cmd(
    file: Annotated[Path, typer.Argument(help="Organism source file (.org).")],
    fmt: Annotated[
        Format, typer.Option("--format", "-f", help="text (for people) or json (for tools).")
    ] = Format.text,
    out: Annotated[
        Path | None, typer.Option("--output", "-o", help="Write here (atomically), not stdout.")
    ] = None,
    force: Annotated[bool, typer.Option("--force", help="Overwrite an existing -o file.")] = False,
    order: Annotated[Order, typer.Option("--order", help=ORDER_HELP)] = Order.written,
    strict: Annotated[
        bool,
        typer.Option(
            "--strict", help="Refuse an organism that is not provably formable (exit 2, no output)."
        ),
    ] = False,
) -> None:
    """Compile an organism: modules, DAM plan and symbol sequence, A* goal cluster.

    Example: shapec compile examples/cross.org --format json -o cross.json
    """
    # Imported here: the DSL parser (lark) is not needed for --version or --help.
    from shapec.compiler.diagnostics import refuse_unformable
    from shapec.compiler.listing import dumps, json_report, text_report
    from shapec.compiler.load import compile_text
    from shapec.dsl.parser import read_source
    from shapec.shipped import resolve_file

    file = resolve_file(file, (".org",))
    source = read_source(file)
    org = compile_text(source, file, order.value)
    if strict:
        refuse_unformable(org, file, source)
    text = dumps(json_report(org)) if fmt is Format.json else text_report(org)
    emit(text, out, force=force)


def register(app: typer.Typer) -> None:
    app.command("compile")(compile_cmd)
