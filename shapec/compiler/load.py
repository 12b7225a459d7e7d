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


def compile_file(path: Path) -> ir.Organism:
    """Compile an organism source file."""
    return compile_text(read_source(path), path)


def compile_text(text: str, path: str | Path = "<string>") -> ir.Organism:
    """Compile organism source text; ``path`` names it in error messages."""
    tree = parse_text(text, path)
    try:
        return compile_ast(tree)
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
