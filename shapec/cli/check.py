"""``shapec check``: validate many organism files, one line each; exit 0 only if all pass.

Formability problems (``compiler.formability``) print as warnings before a file's line;
``--strict`` makes them errors.
"""

from __future__ import annotations

from enum import StrEnum
from pathlib import Path
from typing import Annotated

import typer

from shapec.errors import ShapecError

#: Formability diagnostics printed per file (the rest are counted).
MAX_WARNINGS = 20


class Order(StrEnum):
    written = "written"
    formable = "formable"


class Recruit(StrEnum):
    auto = "auto"
    sequential = "sequential"
    parallel = "parallel"


ORDER_HELP = (
    "written: recruit in the order the source lists sides; formable: re-order siblings so "
    "that every module stays reachable."
)
RECRUIT_HELP = (
    "Recruitment whose formability is checked: auto (what shapec form --algo dam uses for the "
    "organism's size: sequential up to 10 modules, else parallel), sequential (the token) or "
    "parallel."
)
STRICT_HELP = "Formability warnings are errors (exit 1)."


def check_file(
    path: Path,
    shown: Path | None = None,
    *,
    order: str = "written",
    recruit: str = "auto",
    strict: bool = False,
) -> tuple[bool, list[str]]:
    """(passed, the lines to print) for one file: diagnostics, then its summary line;
    ``shown`` is the name the user typed; ``recruit`` "auto" is the DAM former's choice for
    the organism's size."""
    # Imported here: lark and numpy are not needed for --version or --help.
    from shapec.compiler.diagnostics import diagnostics
    from shapec.compiler.load import compile_text
    from shapec.compiler.schedule import check
    from shapec.dsl.parser import read_source

    try:
        text = read_source(path)
        org = compile_text(text, path, order)
    except ShapecError as err:
        return False, [err.render().splitlines()[0]]
    if recruit == "auto":
        from shapec.formers import registry

        recruit = registry.recruitment("dam", len(org.modules))
    result = check(org, recruit)
    found = diagnostics(org, result, path, text)
    lines = [(w.as_error() if strict else w).render() for w in found[:MAX_WARNINGS]]
    if len(found) > MAX_WARNINGS:
        lines.append(f"{path}: ... {len(found) - MAX_WARNINGS:,} more modules cannot be reached")
    size = f"{len(org.modules):,} modules"
    name = shown or path
    if not found:
        return True, [*lines, f"{name}: ok ({size})"]
    what = f"{len(found):,} {'module' if len(found) == 1 else 'modules'} not reachable"
    if strict:
        return False, [*lines, f"{name}: failed ({size}; {what}, {recruit} recruitment)"]
    return True, [*lines, f"{name}: ok ({size}; {what}, {recruit} recruitment)"]


def check(
    files: Annotated[list[Path], typer.Argument(help="Organism source files (.org).")],
    strict: Annotated[bool, typer.Option("--strict", help=STRICT_HELP)] = False,
    order: Annotated[Order, typer.Option("--order", help=ORDER_HELP)] = Order.written,
    recruit: Annotated[Recruit, typer.Option("--recruit", help=RECRUIT_HELP)] = Recruit.auto,
) -> None:
    """Check organism files: one line per file, exit status 1 if any fails.

    A module a square cannot reach once the modules before it are docked is a warning
    (with --strict, an error). Example: shapec check examples/*.org --strict
    """
    from shapec.shipped import resolve_file

    failed = 0
    for path in files:
        ok, lines = check_file(
            resolve_file(path, (".org",)),
            path,
            order=order.value,
            recruit=recruit.value,
            strict=strict,
        )
        failed += not ok
        for line in lines:
            typer.echo(line)
    if failed:
        raise typer.Exit(1)


def register(app: typer.Typer) -> None:
    app.command("check")(check)
