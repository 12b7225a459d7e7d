"""Static checks of an organism AST, before any piece is expanded.

Everything that can be said from the text alone is said here, at the exact place it was
written: sides that do not exist on a module or are used twice, names that are not
parameters, pieces that are undefined, defined twice, called with the wrong number of
arguments, or that use themselves. Errors are ``SourceError`` without a file (the caller
attaches it).
"""

from __future__ import annotations

import difflib
from collections.abc import Iterator

from shapec.dsl import ast
from shapec.errors import Note, SourceError, Span
from shapec.lattice import CHILD_SIDES, SEED_SIDES

KEYWORDS = ("organism", "seed", "piece", "module", "chain")

Pieces = dict[str, ast.PieceDef]


def check(file: ast.OrganismFile) -> Pieces:
    """Check the whole file; return its pieces by name."""
    pieces = _piece_table(file)
    for piece in pieces.values():
        _check_params(piece)
    _check_tree(file.seed.block, seed=True, params=None, pieces=pieces)
    for piece in pieces.values():
        names = {p.name for p in piece.params}
        _check_node_tree(piece.body, names, pieces, piece.name)
    _check_cycles(pieces)
    return pieces


def _piece_table(file: ast.OrganismFile) -> Pieces:
    pieces: Pieces = {}
    for piece in file.pieces:
        if piece.name in pieces:
            raise defined_twice(piece.name, piece.name_span, pieces[piece.name].name_span)
        pieces[piece.name] = piece
    return pieces


def defined_twice(name: str, span: Span, first: Span) -> SourceError:
    """The error for a second definition of piece ``name``."""
    return SourceError(
        f"piece {name!r} is defined twice", span, notes=[Note(first, "first defined here")]
    )


def _check_params(piece: ast.PieceDef) -> None:
    seen: dict[str, Span] = {}
    with_default: ast.Param | None = None
    for param in piece.params:
        if param.name in seen:
            raise SourceError(
                f"parameter {param.name!r} of piece {piece.name!r} is named twice",
                param.span,
                notes=[Note(seen[param.name], "first named here")],
            )
        if param.default is None and with_default is not None:
            raise SourceError(
                f"parameter {param.name!r} needs a default: it follows "
                f"{with_default.name!r}, which has one",
                param.span,
            )
        if param.default is not None:
            with_default = param
            # A default may use the parameters before it, like any expression in the piece.
            _check_expr(param.default, set(seen), piece.name)
        seen[param.name] = param.span


def _walk_blocks(node: ast.Node) -> Iterator[ast.Node]:
    """Every node of a tree, without recursion (trees can be deep)."""
    stack = [node]
    while stack:
        n = stack.pop()
        yield n
        block = n.block if isinstance(n, ast.ModuleNode | ast.ChainNode) else None
        if block is not None:
            stack.extend(e.node for e in reversed(block.entries))


def _check_node_tree(
    root: ast.Node, params: set[str] | None, pieces: Pieces, piece: str | None
) -> None:
    for node in _walk_blocks(root):
        if isinstance(node, ast.ChainNode):
            _check_expr(node.length, params, piece)
        if isinstance(node, ast.ModuleNode | ast.ChainNode) and node.block is not None:
            _check_sides(node.block, seed=False)
        if isinstance(node, ast.PieceUse):
            _check_use(node, pieces)
            for arg in node.args:
                _check_expr(arg, params, piece)


def _check_tree(block: ast.Block, seed: bool, params: set[str] | None, pieces: Pieces) -> None:
    _check_sides(block, seed=seed)
    for entry in block.entries:
        _check_node_tree(entry.node, params, pieces, None)


def _check_sides(block: ast.Block, seed: bool) -> None:
    seen: dict[str, Span] = {}
    for entry in block.entries:
        check_side(entry.side, entry.side_span, seen, seed)


def check_side(side: str, span: Span, seen: dict[str, Span], seed: bool) -> None:
    """One entry of a block: its side must exist there and not be in ``seen`` (then added)."""
    allowed = SEED_SIDES if seed else CHILD_SIDES
    if side not in allowed:
        raise SourceError(_bad_side_message(side, seed), span)
    if side in seen:
        raise SourceError(
            f"side {side} is used twice on one module",
            span,
            notes=[Note(seen[side], "first used here")],
        )
    seen[side] = span


def _bad_side_message(side: str, seed: bool) -> str:
    allowed = SEED_SIDES if seed else CHILD_SIDES
    where = "the seed" if seed else "a non-seed module"
    msg = f"side {side!r} does not exist on {where}; its sides are {', '.join(allowed)}"
    if side.upper() in allowed:
        return msg + f" (sides are upper case: {side.upper()})"
    if not seed and side in SEED_SIDES:
        return msg + " (it docks with its front F; M is its back)"
    if seed and side == "M":
        return msg + " (M is the back of a docked module; the seed's back is B)"
    return msg


def _check_expr(expr: ast.Expr, params: set[str] | None, piece: str | None) -> None:
    stack: list[ast.Expr] = [expr]
    while stack:
        e = stack.pop()
        if isinstance(e, ast.BinOp):
            stack += [e.left, e.right]
        elif isinstance(e, ast.Var) and (params is None or e.name not in params):
            raise SourceError(unknown_name_message(e.name, params, piece), e.span)


def unknown_name_message(name: str, params: set[str] | None, piece: str | None) -> str:
    """What to say of a name that is not a parameter where it is used."""
    if piece is None:
        return f"unknown name {name!r}: names stand for piece parameters, inside a piece"
    known = sorted(params or ())
    msg = f"unknown name {name!r} in piece {piece!r}"
    if known:
        msg += f"; its parameters are {', '.join(known)}"
        close = difflib.get_close_matches(name, known, n=1)
        if close:
            msg += f" (did you mean {close[0]!r}?)"
    else:
        msg += "; it has no parameters"
    return msg


def _check_use(use: ast.PieceUse, pieces: Pieces) -> None:
    piece = pieces.get(use.name)
    if piece is None:
        msg = f"undefined piece {use.name!r}"
        if use.name in KEYWORDS:
            msg += f" ({use.name!r} is a keyword and cannot be used here)"
        else:
            close = difflib.get_close_matches(use.name, [*pieces, "module", "chain"], n=1)
            if close:
                msg += f" (did you mean {close[0]!r}?)"
        raise SourceError(msg, use.span)
    most = len(piece.params)
    least = sum(1 for p in piece.params if p.default is None)
    if not least <= len(use.args) <= most:
        want = str(most) if least == most else f"{least} to {most}"
        sig = ", ".join(p.name for p in piece.params)
        raise SourceError(
            f"piece {use.name!r} takes {want} argument{'s' if want != '1' else ''} "
            f"({sig or 'none'}), got {len(use.args)}",
            use.span,
            notes=[Note(piece.name_span, "defined here")],
        )


def _uses(node: ast.Node) -> Iterator[ast.PieceUse]:
    for n in _walk_blocks(node):
        if isinstance(n, ast.PieceUse):
            yield n


def _check_cycles(pieces: Pieces) -> None:
    """A piece that uses itself, directly or through others, would never end."""
    done: set[str] = set()
    for start in pieces:
        if start in done:
            continue
        # Iterative DFS; `path` holds the pieces being expanded and the use that led on.
        path: list[tuple[str, Iterator[ast.PieceUse]]] = [(start, _uses(pieces[start].body))]
        on_path = {start}
        while path:
            name, uses = path[-1]
            use = next(uses, None)
            if use is None:
                path.pop()
                on_path.discard(name)
                done.add(name)
                continue
            if use.name in on_path:
                names = [n for n, _ in path]
                cycle = [*names[names.index(use.name) :], use.name]
                raise SourceError(
                    f"piece {use.name!r} uses itself: {' -> '.join(cycle)}",
                    use.span,
                    notes=[Note(pieces[use.name].name_span, f"piece {use.name!r} is defined here")],
                )
            if use.name not in done and use.name in pieces:
                path.append((use.name, _uses(pieces[use.name].body)))
                on_path.add(use.name)
