"""Source -> Organism: parse, check, expand pieces and chains, lay out with ``ir.build``.

Every ``SourceError`` leaving here carries the file name and text, so it renders as
``FILE:LINE:COL: error: WHAT`` with the source line and a caret.
"""

from __future__ import annotations

from pathlib import Path

from shapec.compiler import ir
from shapec.dsl import ast
from shapec.dsl.check import check
from shapec.dsl.expand import expand, origin_notes
from shapec.dsl.parser import parse_text, read_source
from shapec.errors import Note, SourceError


def compile_file(path: Path, order: str = "written") -> ir.Organism:
    """Compile an organism source file; ``order="formable"`` re-orders siblings so that every
    module stays reachable (``compiler.order``; raises ``NoFormableOrder`` if none is found)."""
    return compile_text(read_source(path), path, order)


def compile_text(text: str, path: str | Path = "<string>", order: str = "written") -> ir.Organism:
    """Compile organism source text; ``path`` names it in error messages."""
    tree = parse_text(text, path)
    try:
        org = compile_ast(tree)
        if order == "formable":
            from shapec.compiler.order import formable_order

            try:
                org = formable_order(org)[0]
            except SourceError as err:
                raise _explain(err) from None
        elif order != "written":
            raise ValueError(f"order must be 'written' or 'formable', not {order!r}")
        return org
    except SourceError as err:
        raise err.with_source(path, text) from None


def compile_ast(tree: ast.OrganismFile) -> ir.Organism:
    """Check, expand and lay out a parsed file (errors without a file attached)."""
    pieces = check(tree)
    root = expand(tree, pieces)
    try:
        return ir.build(tree.name, root, tree.description)
    except SourceError as err:
        raise _explain(err) from None


def _explain(err: SourceError) -> SourceError:
    """Re-point an error from ``ir.build`` at what the author wrote (see ``origin_notes``)."""
    primary, message, notes = origin_notes(err.span, err.message)
    for note in err.notes:
        span, text, inner = origin_notes(note.span, note.message)
        notes += [Note(span, text), *inner]
    return SourceError(message, primary, notes=notes)
