"""``shapec import``: an ASCII bitmap of ``#`` cells -> organism source."""

from __future__ import annotations

import re
from pathlib import Path
from typing import TYPE_CHECKING, Annotated

import typer

from shapec.cli.check import ORDER_HELP, Order
from shapec.cli.output import emit
from shapec.errors import OptionError, SourceWarning

if TYPE_CHECKING:
    from shapec.dsl.bitmap import Candidate

PARALLEL_NOTE = (
    "Every module stays reachable in parallel recruitment, with the holds `shapec compile` lists."
)
ORDER_NOTE = "Siblings are in an order in which every module stays reachable."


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
    order: Annotated[Order, typer.Option("--order", help=ORDER_HELP)] = Order.formable,
) -> None:
    """Turn a drawing into organism source: a central seed and a spanning tree in which
    (by default) every module stays reachable in the recruitment the DAM former will use
    (parallel above 10 modules: a tree peeled off the drawing, farthest cells first;
    sequential: siblings in a formable order). --order written: the breadth-first tree.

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
    text = read_source(bitmap)
    if order is Order.formable:
        source = imported_source(text, bitmap, name)
    else:
        source = import_bitmap(text, bitmap, name)
    emit(source, out, force=force)


def _formable(candidates: list[Candidate], path: Path, text: str) -> tuple[Candidate, str | None]:
    """The first candidate tree every module of which stays reachable in the recruitment the
    DAM former uses for its size (``DamConfig.recruit_for``), and the header's sentence on
    it: parallel, the tree has a schedule (``compiler.schedule``); sequential, it has a
    formable sibling order (``compiler.order``). If none has, a warning naming the cells of
    the first, and the first as it is."""
    from shapec.compiler.formability import Checker
    from shapec.compiler.ir import build
    from shapec.compiler.order import NoFormableOrder, formable_order, tree_of
    from shapec.compiler.schedule import parallel_schedule
    from shapec.formers import registry

    orgs = [build("imported", c.tree) for c in candidates]
    checkers = [Checker(org) for org in orgs]
    if registry.recruitment("dam", len(orgs[0])) == "parallel":
        first = None
        for cand, org, checker in zip(candidates, orgs, checkers, strict=True):
            schedule = parallel_schedule(org, checker)
            if schedule.formable:
                return cand, PARALLEL_NOTE
            first = first or (org, schedule)
        assert first is not None
        org, schedule = first
        p = schedule.problems[0]
        cells = ", ".join(str(q.cell) for q in schedule.problems[:6])
        more = len(schedule.problems) - 6
        message = (
            f"no candidate tree makes every module reachable in parallel recruitment: the "
            f"modules at {cells}{f' and {more:,} more' if more > 0 else ''} stay closed in "
            f"(the one at {p.cell} by the modules at "
            f"{', '.join(str(org.modules[b].cell) for b in p.blockers[:4])})"
        )
        span = org.modules[p.module].span
        typer.echo(SourceWarning(message, span, path=path, text=text).render(), err=True)
        return candidates[0], None
    for cand, org, checker in zip(candidates, orgs, checkers, strict=True):
        if checker.check(org, explained=0).formable:  # formable as it is: no search
            return cand, None
    failures: list[NoFormableOrder] = []
    for cand, org, checker in zip(candidates, orgs, checkers, strict=True):
        try:
            new = formable_order(org, checker)[0]
        except NoFormableOrder as err:
            failures.append(err)
            continue
        return cand.with_tree(tree_of(new)), ORDER_NOTE
    err = failures[0]
    warning = SourceWarning(err.message, err.span, path=path, text=text, notes=err.notes)
    typer.echo(warning.render(), err=True)
    return candidates[0], None


def imported_source(text: str, path: Path, name: str | None = None) -> str:
    """What ``shapec import`` writes for a drawing by default (warnings go to stderr)."""
    from shapec.compiler.formability import DrawingPeel
    from shapec.dsl.bitmap import import_bitmap

    return import_bitmap(text, path, name, lambda c: _formable(c, path, text), DrawingPeel)


def register(app: typer.Typer) -> None:
    app.command("import")(import_cmd)
