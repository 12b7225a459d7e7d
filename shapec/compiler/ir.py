"""The Organism IR: a tree of modules on the integer lattice, ids in recruitment order.

``build`` lays the DSL's ``TreeNode`` tree out on the lattice (conventions in
``shapec.lattice``) and checks sides, overlaps and the size cap.
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass, field

from shapec.dsl.tree import TreeNode
from shapec.errors import Note, SourceError, Span
from shapec.lattice import CHILD_SIDES, MAX_MODULES, SEED_SIDES, Cell, Heading, child_pose


@dataclass(frozen=True)
class Module:
    """One module of an organism. ``side`` is the parent's side it docks to (None for the seed)."""

    id: int
    parent: int | None
    side: str | None
    cell: Cell
    heading: Heading
    span: Span | None = field(default=None, compare=False, repr=False)


@dataclass(frozen=True)
class Organism:
    """A compiled organism: ``modules[i].id == i``; the seed is module 0."""

    name: str
    modules: tuple[Module, ...]
    description: str | None = None
    children: tuple[tuple[int, ...], ...] = field(default=(), compare=False, repr=False)

    def __post_init__(self) -> None:
        if not self.children:
            kids: list[list[int]] = [[] for _ in self.modules]
            for m in self.modules[1:]:
                assert m.parent is not None
                kids[m.parent].append(m.id)
            object.__setattr__(self, "children", tuple(tuple(k) for k in kids))

    def __len__(self) -> int:
        return len(self.modules)

    def __iter__(self) -> Iterator[Module]:
        return iter(self.modules)

    @property
    def seed(self) -> Module:
        return self.modules[0]

    def cells(self) -> list[Cell]:
        """Lattice cells of all modules, by id."""
        return [m.cell for m in self.modules]

    def subtree(self, root: int) -> list[int]:
        """Ids of ``root`` and all modules below it, depth first in written order."""
        out, stack = [], [root]
        while stack:
            m = stack.pop()
            out.append(m)
            stack.extend(reversed(self.children[m]))
        return out


def _err(message: str, span: Span | None, notes: list[Note] | None = None) -> SourceError:
    return SourceError(message, span or Span(1, 1), notes=notes)


def _check_sides(node: TreeNode, is_seed: bool) -> None:
    allowed = SEED_SIDES if is_seed else CHILD_SIDES
    seen: dict[str, Span | None] = {}
    for k, (side, _) in enumerate(node.children):
        span = node.side_spans[k] if k < len(node.side_spans) else node.span
        if side not in allowed:
            what = "the seed" if is_seed else "a non-seed module"
            raise _err(
                f"side {side!r} does not exist on {what}; its sides are {', '.join(allowed)}",
                span,
            )
        if side in seen:
            raise _err(
                f"side {side!r} used twice on one module",
                span,
                [Note(seen[side] or Span(1, 1), "first used here")],
            )
        seen[side] = span


def build(name: str, root: TreeNode, description: str | None = None) -> Organism:
    """Lay a written tree out on the lattice; ids follow the DAM recruitment order.

    Recruitment order (the thesis' token): a module holding the token recruits on all its
    sides in written order, then hands the token to each child in turn, depth first. Raises
    ``SourceError`` (without a file; the caller attaches it) on bad sides, overlaps and size.
    """
    modules: list[Module] = [Module(0, None, None, (0, 0), 0, root.span)]
    occupied: dict[Cell, Module] = {(0, 0): modules[0]}
    nodes: list[TreeNode] = [root]
    stack: list[int] = [0]  # modules still to receive the token, next on top
    while stack:
        k = stack.pop()
        node, parent = nodes[k], modules[k]
        _check_sides(node, is_seed=k == 0)
        first_child = len(modules)
        for j, (side, child) in enumerate(node.children):
            cell, heading = child_pose(parent.cell, parent.heading, side)
            span = child.span or (node.side_spans[j] if j < len(node.side_spans) else None)
            mod = Module(len(modules), k, side, cell, heading, span)
            if cell in occupied:
                other = occupied[cell]
                raise _err(
                    f"two modules in lattice cell {cell}",
                    span,
                    [Note(other.span or Span(1, 1), "the other module in that cell")],
                )
            if len(modules) >= MAX_MODULES:
                raise _err(f"organism has more than {MAX_MODULES:,} modules (the size cap)", span)
            occupied[cell] = mod
            modules.append(mod)
            nodes.append(child)
        # Hand the token to the children in written order: push them reversed.
        stack.extend(range(len(modules) - 1, first_child - 1, -1))
    return Organism(name=name, modules=tuple(modules), description=description)
