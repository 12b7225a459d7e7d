"""Which part of the organism must come apart before a vacancy can be filled again.

The seed decides it from what it knows: the organism's tree (it was given the whole plan or
sequence, ``shapec.formers.dam.subtrees``) and the cells on its organism map (the bus' JOINED,
LEFT and VACANT notices). The lattice model of docking is the compiler's
(``shapec.compiler.formability``): a unit square drives straight through free cells, turns only
where its four edge-neighbours are free, and docks by a last straight move from the approach
cell beyond its cell. A lost part is re-grown in its plan order (ids ascending), each module
with everything else on the map docked; when a module of it cannot be reached, the seed looks
for a **blocking part**: a present module whose subtree, taken off leaves first (each leaver
backs out the way it came in), opens the way, after which the lost part and then the blocking
part are grown again in their plan orders. It tries the modules met by the failed search (the
walls of the reachable region) and their ancestors, smallest subtree first, then all the walls
together. Modules that hold the lost part's parent (the parent and its ancestors) never leave.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Iterable
from dataclasses import dataclass

from shapec.formers.dam.subtrees import Node, below
from shapec.lattice import DIRECTIONS, Cell

#: Candidate blocking parts tried at most (each try re-checks the regrowth).
MAX_CANDIDATES = 24


@dataclass(frozen=True)
class Decision:
    """The seed's plan for one vacancy: the roots of the blocking parts (empty: none needed),
    every module they take off, and whether the lost part can be grown again at all."""

    roots: tuple[int, ...]
    removed: tuple[int, ...]
    feasible: bool


def search(occupied: set[Cell], cell: Cell, direction: int) -> tuple[bool, set[Cell]]:
    """Can a unit square reach ``cell`` by a last straight move in world ``direction`` (the
    module's heading: it faces its parent) with ``occupied`` docked; and the cells it reached
    (backwards from the docking pose, as ``compiler.formability.approach_path``)."""
    if cell in occupied:
        return False, set()
    dx, dy = DIRECTIONS[direction]
    start = (cell[0] - dx, cell[1] - dy)
    if start in occupied:
        return False, {cell}
    pts = [*occupied, cell]
    x0, x1 = min(p[0] for p in pts) - 1, max(p[0] for p in pts) + 1
    y0, y1 = min(p[1] for p in pts) - 1, max(p[1] for p in pts) + 1
    first = (start, direction & 1)
    seen = {(cell, direction & 1), first}
    queue = deque([first])
    while queue:
        (x, y), ax = queue.popleft()
        if not (x0 < x < x1 and y0 < y < y1):
            return True, {c for c, _ in seen}
        moves = []
        for d in (ax, ax + 2):
            nxt = (x + DIRECTIONS[d][0], y + DIRECTIONS[d][1])
            if nxt not in occupied:
                moves.append((nxt, ax))
        if all((x + ddx, y + ddy) not in occupied for ddx, ddy in DIRECTIONS):
            moves.append(((x, y), 1 - ax))
        for s in moves:
            if s not in seen:
                seen.add(s)
                queue.append(s)
    return False, {c for c, _ in seen}


def _first_unreachable(
    tree: dict[int, Node], occupied: set[Cell], order: Iterable[int]
) -> tuple[int | None, set[Cell]]:
    """Grow ``order`` one module at a time onto ``occupied`` (changed in place): the first
    module that cannot be reached and the cells its search met (None: all docked)."""
    for m in order:
        node = tree[m]
        ok, seen = search(occupied, node.cell, node.heading)
        if not ok:
            return m, seen
        occupied.add(node.cell)
    return None, set()


def _leaves_out(tree: dict[int, Node], occupied: set[Cell], removed: list[int]) -> bool:
    """Can ``removed`` leave leaves first (the highest id first), each backing out the way it
    would dock? ``occupied`` loses their cells (in place)."""
    for m in sorted(removed, reverse=True):
        node = tree[m]
        occupied.discard(node.cell)
        if not search(occupied, node.cell, node.heading)[0]:
            return False
    return True


def decide(
    tree: dict[int, Node], cells: dict[Cell, int], lost: Iterable[int], parent: int | None
) -> Decision:
    """The blocking part to take off before re-growing ``lost`` (organism ids of ``tree``)
    from its ``parent`` (organism id), with ``cells`` (the map: cell -> organism id) docked."""
    lost = sorted(lost)
    protected = set()
    while parent is not None:
        protected.add(parent)
        parent = tree[parent].parent
    at = {c: o for c, o in cells.items() if o >= 0 and o in tree}

    def attempt(roots: tuple[int, ...]) -> tuple[bool, tuple[int, ...], set[Cell]]:
        removed = sorted({m for r in roots for m in below(tree, r) if tree[m].cell in at})
        occupied = set(cells)
        if not _leaves_out(tree, occupied, removed):
            return False, tuple(removed), set()
        bad, seen = _first_unreachable(tree, occupied, [*lost, *removed])
        return bad is None, tuple(removed), seen

    ok, _, seen = attempt(())
    if ok:
        return Decision((), (), True)
    tried: set[tuple[int, ...]] = set()
    walls = _walls(seen, cells, at)
    candidates = []
    for w in sorted(walls):
        m: int | None = w
        while m is not None and m not in protected:
            candidates.append(m)
            m = tree[m].parent
    candidates = sorted(set(candidates), key=lambda m: (len(below(tree, m)), m))
    for root in candidates[:MAX_CANDIDATES]:
        tried.add((root,))
        ok, removed, _ = attempt((root,))
        if ok:
            return Decision((root,), removed, True)
    together = tuple(sorted(w for w in walls if w not in protected))
    if together and together not in tried:
        ok, removed, _ = attempt(together)
        if ok:
            return Decision(together, removed, True)
    return Decision((), (), False)


def _walls(seen: set[Cell], cells: dict[Cell, int], at: dict[Cell, int]) -> set[int]:
    """The present modules next to the cells a failed search reached (each blocks a move or a
    turn there)."""
    out = set()
    for x, y in seen:
        for dx, dy in DIRECTIONS:
            org = at.get((x + dx, y + dy))
            if org is not None:
                out.add(org)
    return out
