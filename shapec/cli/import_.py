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
    from shapec.dsl.tree import TreeNode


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
    """Turn a drawing into organism source: a central seed, a breadth-first tree, and
    (by default) siblings in an order in which every module stays reachable.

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
    arrange = None
    if order is Order.formable:

        def arrange(trees: list[TreeNode]) -> TreeNode:
            return _formable(trees, bitmap, text)

    source = import_bitmap(text, bitmap, name, arrange)
    emit(source, out, force=force)


def _formable(trees: list[TreeNode], path: Path, text: str) -> TreeNode:
    """The first tree with a formable sibling order, in that order; if none has one, a
    warning naming the cells of the best attempt and the first tree as it is."""
    from shapec.compiler.formability import Checker
    from shapec.compiler.ir import build
    from shapec.compiler.order import NoFormableOrder, formable_order, tree_of

    orgs = [build("imported", tree) for tree in trees]
    checkers = [Checker(org) for org in orgs]
    for org, checker in zip(orgs, checkers, strict=True):
        if checker.check(org, explained=0).formable:  # formable as it is: no search
            return tree_of(org)
    failures: list[NoFormableOrder] = []
    for org, checker in zip(orgs, checkers, strict=True):
        try:
            return tree_of(formable_order(org, checker)[0])
        except NoFormableOrder as err:
            failures.append(err)
    err = failures[0]
    warning = SourceWarning(err.message, err.span, path=path, text=text, notes=err.notes)
    typer.echo(warning.render(), err=True)
    return trees[0]


def register(app: typer.Typer) -> None:
    app.command("import")(import_cmd)
