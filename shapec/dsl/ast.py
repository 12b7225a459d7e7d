"""The organism AST: frozen dataclasses built by the parser, every node with its source span.

Spans never take part in equality, so two sources that say the same thing (however laid out)
give equal ASTs; that is what the formatter's round-trip tests compare.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from shapec.errors import Span

NO_SPAN = Span(1, 1)


# --- integer expressions -------------------------------------------------------------------


@dataclass(frozen=True)
class Number:
    """An integer literal."""

    value: int
    span: Span = field(default=NO_SPAN, compare=False, repr=False)


@dataclass(frozen=True)
class Var:
    """A piece parameter used inside that piece's body."""

    name: str
    span: Span = field(default=NO_SPAN, compare=False, repr=False)


@dataclass(frozen=True)
class BinOp:
    """``left OP right`` with OP one of ``+``, ``-``, ``*``."""

    op: str
    left: Expr
    right: Expr
    span: Span = field(default=NO_SPAN, compare=False, repr=False)


Expr = Number | Var | BinOp


# --- module trees --------------------------------------------------------------------------


@dataclass(frozen=True)
class Block:
    """``{ SIDE: node ... }``: the children of one module, in written (recruitment) order."""

    entries: tuple[Entry, ...] = ()
    span: Span = field(default=NO_SPAN, compare=False, repr=False)


@dataclass(frozen=True)
class ModuleNode:
    """``module`` or ``module { ... }``: one module and its children."""

    block: Block | None = None
    span: Span = field(default=NO_SPAN, compare=False, repr=False)


@dataclass(frozen=True)
class ChainNode:
    """``chain N`` or ``chain N { ... }``: N modules in a line on M, the block on the last."""

    length: Expr
    block: Block | None = None
    span: Span = field(default=NO_SPAN, compare=False, repr=False)


@dataclass(frozen=True)
class PieceUse:
    """``name`` or ``name(arg, ...)``: the module tree a piece definition stands for."""

    name: str
    args: tuple[Expr, ...] = ()
    span: Span = field(default=NO_SPAN, compare=False, repr=False)


Node = ModuleNode | ChainNode | PieceUse


@dataclass(frozen=True)
class Entry:
    """``SIDE: node``: the node docks with its front to side SIDE of the enclosing module."""

    side: str
    node: Node
    side_span: Span = field(default=NO_SPAN, compare=False, repr=False)
    span: Span = field(default=NO_SPAN, compare=False, repr=False)


# --- top level ------------------------------------------------------------------------------


@dataclass(frozen=True)
class Param:
    """A piece parameter, optionally with a default value."""

    name: str
    default: Expr | None = None
    span: Span = field(default=NO_SPAN, compare=False, repr=False)


@dataclass(frozen=True)
class PieceDef:
    """``piece NAME(params) = node`` or ``piece NAME(params) { ... }`` (= ``module { ... }``)."""

    name: str
    params: tuple[Param, ...]
    body: Node
    span: Span = field(default=NO_SPAN, compare=False, repr=False)
    name_span: Span = field(default=NO_SPAN, compare=False, repr=False)


@dataclass(frozen=True)
class SeedDef:
    """``seed { ... }``: the seed module (sides F, R, B, L) and everything docked to it."""

    block: Block
    span: Span = field(default=NO_SPAN, compare=False, repr=False)


@dataclass(frozen=True)
class OrganismFile:
    """A whole source file. ``items`` keeps pieces and the seed in written order."""

    name: str
    description: str | None
    items: tuple[PieceDef | SeedDef, ...]
    span: Span = field(default=NO_SPAN, compare=False, repr=False)
    name_span: Span = field(default=NO_SPAN, compare=False, repr=False)

    @property
    def seed(self) -> SeedDef:
        return next(i for i in self.items if isinstance(i, SeedDef))

    @property
    def pieces(self) -> tuple[PieceDef, ...]:
        return tuple(i for i in self.items if isinstance(i, PieceDef))
