"""The plain module tree the DSL front end produces: what ``compiler.ir.build`` lays out."""

from __future__ import annotations

from dataclasses import dataclass

from shapec.errors import Span


@dataclass(frozen=True)
class TreeNode:
    """A module as written: its children in written (recruitment) order, with source spans.

    The DSL front end expands pieces and chains into this plain tree (``dsl.expand``);
    ``shapec import`` builds one from a bitmap (``dsl.bitmap``); ``compiler.ir.build`` lays it
    out on the lattice.
    """

    children: tuple[tuple[str, TreeNode], ...] = ()
    span: Span | None = None
    side_spans: tuple[Span | None, ...] = ()
