"""Expansion: a checked AST -> the plain ``TreeNode`` tree that ``ir.build`` lays out.

Pieces are replaced by their bodies (arguments bound), chains by k modules on M. Each
module's span remembers where it came from (``Origin``): the piece uses that led to it,
outermost first, and its place in a chain, so errors found later can point at the use site
the author wrote and at the body line inside the piece.
"""

from __future__ import annotations

from dataclasses import dataclass

from shapec.dsl import ast
from shapec.dsl.check import Pieces
from shapec.dsl.limits import MAX_VALUE
from shapec.dsl.tree import TreeNode
from shapec.errors import Note, SourceError, Span
from shapec.lattice import MAX_MODULES

Via = tuple[tuple[str, Span], ...]  # (piece name, span of its use), outermost first
Env = dict[str, int]


@dataclass(frozen=True)
class Origin(Span):
    """A module's span plus how it got there: piece uses (``via``), place in a chain."""

    via: Via = ()
    index: int = 0  # 1-based place in a chain of ``length`` modules; 0 if not in a chain
    length: int = 0


def origin_notes(span: Span, what: str) -> tuple[Span, str, list[Note]]:
    """Where to point for a module: (primary span, description, notes inside pieces).

    The primary span is what the author wrote in the seed tree (the outermost piece use);
    the notes walk into the pieces down to the body that made the module.
    """
    if not isinstance(span, Origin):
        return span, what, []
    place = _plain(span)
    detail = f"module {span.index} of this chain of {span.length}" if span.length > 1 else ""
    if not span.via:
        return place, f"{what} ({detail})" if detail else what, []
    notes: list[Note] = []
    for (outer, _), (inner, use) in zip(span.via, span.via[1:], strict=False):
        notes.append(Note(use, f"in piece {outer!r}, piece {inner!r} is used here"))
    last = span.via[-1][0]
    notes.append(Note(place, f"in piece {last!r}" + (f": {detail}" if detail else "")))
    return span.via[0][1], f"{what} (in piece {span.via[0][0]!r} used here)", notes


def _plain(span: Span) -> Span:
    return Span(span.line, span.column, span.end_line, span.end_column)


def _origin(span: Span, via: Via, index: int = 0, length: int = 0) -> Origin:
    return Origin(span.line, span.column, span.end_line, span.end_column, via, index, length)


def evaluate(expr: ast.Expr, env: Env) -> int:
    """The value of an integer expression (names were checked already), without recursion.

    A value beyond ``MAX_VALUE`` at any step is a ``SourceError`` at the operation that made
    it: no cap needs more, and Python's integers would otherwise grow without bound.
    """
    values: list[int] = []
    work: list[ast.Expr | ast.BinOp] = [expr]
    done: set[int] = set()  # ids of BinOps whose operands are on ``values``
    while work:
        e = work.pop()
        if isinstance(e, ast.Number):
            values.append(e.value)
        elif isinstance(e, ast.Var):
            values.append(env[e.name])
        elif id(e) in done:
            done.discard(id(e))
            right, left = values.pop(), values.pop()
            v = left + right if e.op == "+" else left - right if e.op == "-" else left * right
            if abs(v) > MAX_VALUE:
                raise SourceError(f"value too large: beyond ±{MAX_VALUE:,}", e.span)
            values.append(v)
        else:
            done.add(id(e))
            work += [e, e.right, e.left]
    (value,) = values
    return value


def _error(message: str, span: Span, via: Via) -> SourceError:
    primary, message, notes = origin_notes(_origin(span, via), message)
    return SourceError(message, primary, notes=notes)


@dataclass
class _Finish:
    """Build a module from its finished children (the last ``len(entries)`` results)."""

    entries: tuple[ast.Entry, ...]
    span: Span
    via: Via
    chain: int  # 0 for a module, else the chain's length


class _Expander:
    def __init__(self, pieces: Pieces) -> None:
        self.pieces = pieces
        self.count = 1  # the seed
        self.values: dict[tuple[int, tuple[tuple[str, int], ...]], int] = {}

    def add(self, k: int, span: Span, via: Via) -> None:
        self.count += k
        if self.count > MAX_MODULES:
            raise _error(
                f"organism has more than {MAX_MODULES:,} modules (the size cap)", span, via
            )

    def run(self, seed: ast.SeedDef) -> TreeNode:
        out: list[TreeNode] = []
        work: list[_Finish | tuple[ast.Node, Env, Via]] = [
            _Finish(seed.block.entries, seed.span, (), 0)
        ]
        work.extend((e.node, {}, ()) for e in reversed(seed.block.entries))
        while work:
            item = work.pop()
            if isinstance(item, _Finish):
                out.append(self.finish(item, out))
            else:
                self.schedule(*item, work)
        (root,) = out
        return root

    def schedule(self, node: ast.Node, env: Env, via: Via, work: list) -> None:
        if isinstance(node, ast.PieceUse):
            inner = (*via, (node.name, node.span))
            work.append((self.pieces[node.name].body, self.bind(node, env, via), inner))
            return
        if isinstance(node, ast.ChainNode):
            k = self.evaluate(node.length, env, via)
            if k < 1:
                message = f"a chain has at least 1 module, got a length of {k}"
                raise _error(message, node.length.span, via)
            self.add(k, node.span, via)
        else:
            k = 0
            self.add(1, node.span, via)
        entries = node.block.entries if node.block is not None else ()
        work.append(_Finish(entries, node.span, via, k))
        work.extend((e.node, env, via) for e in reversed(entries))

    def evaluate(self, expr: ast.Expr, env: Env, via: Via) -> int:
        """``evaluate``, remembered per expression and environment (pieces are used often)."""
        key = (id(expr), tuple(env.items()))
        value = self.values.get(key)
        if value is None:
            try:
                value = evaluate(expr, env)
            except SourceError as err:
                raise _error(err.message, err.span, via) from None
            self.values[key] = value
        return value

    def bind(self, use: ast.PieceUse, env: Env, via: Via) -> Env:
        piece = self.pieces[use.name]
        inner = (*via, (use.name, use.span))
        new: Env = {}
        for k, param in enumerate(piece.params):
            if k < len(use.args):
                new[param.name] = self.evaluate(use.args[k], env, via)
            else:
                assert param.default is not None  # arity was checked
                new[param.name] = self.evaluate(param.default, new, inner)
        return new

    @staticmethod
    def finish(item: _Finish, out: list[TreeNode]) -> TreeNode:
        n = len(item.entries)
        kids = out[len(out) - n :]
        del out[len(out) - n :]
        k = item.chain
        span = _origin(item.span, item.via, k, k)
        node = TreeNode(
            children=tuple((e.side, kid) for e, kid in zip(item.entries, kids, strict=True)),
            span=span,
            side_spans=tuple(_origin(e.side_span, item.via) for e in item.entries),
        )
        # A chain of k: the block hangs on the last module, the others continue on M.
        for i in range(k - 1, 0, -1):
            link = _origin(item.span, item.via, i, k)
            node = TreeNode(children=(("M", node),), span=link, side_spans=(link,))
        return node


def expand(file: ast.OrganismFile, pieces: Pieces) -> TreeNode:
    """The seed's module tree with every piece and chain written out."""
    return _Expander(pieces).run(file.seed)
