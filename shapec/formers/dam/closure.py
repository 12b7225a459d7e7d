"""Which part of the organism must come apart before a vacancy can be filled again.

The seed decides it from what it knows: the organism's tree (it was given the whole plan or
sequence, ``shapec.formers.dam.subtrees``) and the cells on its organism map (the bus' JOINED,
LEFT and VACANT notices). The lattice model of docking is the compiler's
(``shapec.compiler.formability``): a unit square drives straight through free cells, turns only
where its four edge-neighbours are free, and docks by a last straight move from the approach
cell beyond its cell. A lost part is grown again in its plan order (sequential: ids ascending;
parallel: each module after its parent and the modules it holds on, the compiler's schedule),
each module with everything else on the map docked. When a module of it cannot be reached,
the seed looks for a **blocking part**: present modules whose subtrees, taken off leaves first
(each leaver backs out the way it came in), open the way, after which the lost part and the
blocking parts are grown again: the lost part first (growth does not keep to ids in
parallel: only holds order it); in parallel recruitment, when that fails or a lost module
holds on a removed one, both together in the schedule's order. It tries the modules next to
the cells the failed search reached and their ancestors, smallest subtree first; when none
opens the whole way it keeps the one that lets the regrowth get farthest and looks again from
where it now fails (greedy, ``MAX_ROUNDS`` roots at most). The lost part's parent and its
ancestors never leave.
"""

from __future__ import annotations

import heapq
from collections import deque
from collections.abc import Iterable, Mapping
from dataclasses import dataclass

from shapec.formers.dam.holds import HoldEntry
from shapec.formers.dam.subtrees import Node, below
from shapec.lattice import DIRECTIONS, Cell

#: Candidate blocking roots tried at most per round (each try re-checks the regrowth), and
#: the rounds of the greedy search (each adds one root).
MAX_CANDIDATES = 24
MAX_ROUNDS = 4


@dataclass(frozen=True)
class Decision:
    """The seed's plan for one vacancy: the roots of the blocking parts (empty: none needed),
    every module they take off, whether the lost part can be grown again at all, whether the
    lost part must be back before the blocking parts grow again, and (none needed) where a
    module docking would close the way."""

    roots: tuple[int, ...]
    removed: tuple[int, ...]
    feasible: bool
    lost_first: bool = True
    #: open without a blocking part: the cells a module docking in would make the seed look
    #: again (the cells the ways in pass and their neighbours)
    watch: frozenset[Cell] = frozenset()


def search(
    occupied: set[Cell], cell: Cell, direction: int, extent: Iterable[Cell] = ()
) -> tuple[bool, set[Cell]]:
    """Can a unit square reach ``cell`` by a last straight move in world ``direction`` (the
    module's heading: it faces its parent) with ``occupied`` docked; and the cells it reached
    (backwards from the docking pose, as ``compiler.formability.approach_path``). It is out
    once past every cell of ``occupied`` and ``extent``: beyond them nothing is docked, so a
    wider ``extent`` gives the same answer, only a longer way (one that no module docking
    inside ``extent`` can close without docking on or next to it)."""
    if cell in occupied:
        return False, set()
    dx, dy = DIRECTIONS[direction]
    start = (cell[0] - dx, cell[1] - dy)
    if start in occupied:
        return False, {cell}
    pts = [*occupied, *extent, cell]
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
    tree: dict[int, Node], occupied: set[Cell], order: Iterable[int], extent: tuple[Cell, ...]
) -> tuple[int | None, set[Cell]]:
    """Grow ``order`` one module at a time onto ``occupied`` (changed in place): the first
    module that cannot be reached and the cells its search met (None: all docked, and the
    cells every search met, each way in led out past ``extent``)."""
    met: set[Cell] = set()
    for m in order:
        node = tree[m]
        ok, seen = search(occupied, node.cell, node.heading, extent)
        if not ok:
            return m, seen
        met |= seen
        occupied.add(node.cell)
    return None, met


def growth_order(
    tree: dict[int, Node], ids: Iterable[int], holds: Mapping[int, tuple[HoldEntry, ...]]
) -> list[int]:
    """``ids`` in an order growth may dock them: each after its parent and after the modules
    it holds on (those among ``ids``), the smallest id first among those ready."""
    todo = set(ids)
    after: dict[int, set[int]] = {m: set() for m in todo}
    for m in todo:
        parent = tree[m].parent
        if parent in todo:
            after[m].add(parent)
        after[m].update(h[0] for h in holds.get(m, ()) if h[0] in todo and h[0] != m)
    waiting: dict[int, list[int]] = {}
    for m, before in after.items():
        for b in before:
            waiting.setdefault(b, []).append(m)
    ready = [m for m, before in after.items() if not before]
    heapq.heapify(ready)
    out = []
    while ready:
        m = heapq.heappop(ready)
        out.append(m)
        for k in waiting.get(m, ()):
            after[k].discard(m)
            if not after[k]:
                heapq.heappush(ready, k)
    return out + sorted(todo - set(out))  # a cycle (none in a compiled schedule) last


def _leaves_out(tree: dict[int, Node], occupied: set[Cell], removed: list[int]) -> bool:
    """Can ``removed`` leave, leaves first, each backing out the way it would dock? The parts
    come apart at once: in each round every module whose children are gone and whose way out
    is open leaves (one whose way is closed waits for a later round). ``occupied`` loses
    their cells (in place)."""
    left = set(removed)
    kids: dict[int, int] = {}
    for m in left:
        parent = tree[m].parent
        if parent in left:
            kids[parent] = kids.get(parent, 0) + 1
    while left:
        ready = [m for m in sorted(left) if not kids.get(m)
                 and search(occupied - {tree[m].cell}, tree[m].cell, tree[m].heading)[0]]
        if not ready:
            return False
        for m in ready:
            left.discard(m)
            occupied.discard(tree[m].cell)
            parent = tree[m].parent
            if parent in kids:
                kids[parent] -= 1
    return True


def decide(
    tree: dict[int, Node],
    cells: dict[Cell, int],
    lost: Iterable[int],
    parent: int | None,
    holds: Mapping[int, tuple[HoldEntry, ...]] | None = None,
) -> Decision:
    """The blocking part to take off before re-growing ``lost`` (organism ids of ``tree``)
    from its ``parent`` (organism id), with ``cells`` (the map: cell -> organism id) docked.
    Sequential recruitment (``holds`` None) grows the lost part first, then the blocking
    parts; parallel recruitment grows them together, ordered by ``holds`` (runtime ids), as
    the first growth was."""
    parallel = holds is not None
    holds = holds or {}
    lost = growth_order(tree, lost, holds)
    protected = set()
    while parent is not None:
        protected.add(parent)
        parent = tree[parent].parent
    at = {c: o for c, o in cells.items() if o >= 0 and o in tree}
    search = _Search(tree, cells, at, lost, protected, holds)
    progress, _, met = search.attempt((), lost_first=not parallel)
    if progress is None:  # open: a module docking next to the ways found may close them
        near = {(x + dx, y + dy) for x, y in met for dx, dy in DIRECTIONS}
        return Decision((), (), True, watch=frozenset(met | near))
    if parallel:  # the lost part first unless a lost module holds on a removed one, else both
        found = search.greedy(lost_first=True) or search.greedy(lost_first=False)
    else:
        found = search.greedy(lost_first=True)
    if found is None:
        return Decision((), (), False)
    roots, removed, lost_first = found
    return Decision(roots, removed, True, lost_first)


#: How far a regrowth got: modules of the lost part placed, less the removed modules not
#: placed again (fewer removed is better).
Score = tuple[int, int]


class _Search:
    """Trying blocking parts for one vacancy (``decide``)."""

    def __init__(
        self,
        tree: dict[int, Node],
        cells: dict[Cell, int],
        at: dict[Cell, int],
        lost: list[int],
        protected: set[int],
        holds: Mapping[int, tuple[HoldEntry, ...]],
    ) -> None:
        self.tree, self.cells, self.at, self.lost = tree, cells, at, lost
        self.protected, self.holds = protected, holds
        # the ways in found lead out past the whole target (no module docks beyond it): a
        # module docking later closes one only on or next to it, where the seed watches
        xs = [n.cell[0] for n in tree.values()]
        ys = [n.cell[1] for n in tree.values()]
        self.extent = ((min(xs), min(ys)), (max(xs), max(ys))) if tree else ()

    def attempt(
        self, roots: tuple[int, ...], lost_first: bool
    ) -> tuple[Score | None, tuple[int, ...], set[Cell]]:
        """Take ``roots`` off and grow everything again: the progress (None: all docked),
        the modules removed and the cells the failed search met. A removed part's module
        cannot leave, or (lost part first) a lost module holds on a removed one: no progress."""
        tree, lost = self.tree, self.lost
        removed = sorted({m for r in roots for m in below(tree, r) if tree[m].cell in self.at})
        occupied = set(self.cells)
        gone = set(removed)
        if lost_first and any(h[0] in gone for m in lost for h in self.holds.get(m, ())):
            return (-1, -(10**9)), tuple(removed), set()
        if not _leaves_out(tree, occupied, removed):
            return (-1, -(10**9)), tuple(removed), set()
        if lost_first:
            order = [*lost, *growth_order(tree, removed, self.holds)]
        else:
            order = growth_order(tree, [*lost, *removed], self.holds)
        bad, seen = _first_unreachable(tree, occupied, order, self.extent)
        if bad is None:
            return None, tuple(removed), seen
        k = order.index(bad)
        placed = sum(1 for m in order[:k] if m not in gone)
        return (placed, (k - placed) - len(removed)), tuple(removed), seen

    def greedy(self, lost_first: bool) -> tuple[tuple[int, ...], tuple[int, ...], bool] | None:
        """Add the root that gets the regrowth farthest, a round at a time, until it is
        all docked (the roots, the removed modules) or no root helps."""
        progress, _, seen = self.attempt((), lost_first)
        assert progress is not None
        roots: tuple[int, ...] = ()
        for _ in range(MAX_ROUNDS):
            taken = {m for r in roots for m in below(self.tree, r)}
            best: tuple[Score, int, set[Cell]] | None = None
            for root in _candidates(self.tree, seen, self.cells, self.at, self.protected,
                                    taken)[:MAX_CANDIDATES]:  # fmt: skip
                score, removed, failed = self.attempt((*roots, root), lost_first)
                if score is None:
                    return (*roots, root), removed, lost_first
                if best is None or score > best[0]:
                    best = (score, root, failed)
            if best is None or best[0] <= progress:
                return None
            progress, roots, seen = best[0], (*roots, best[1]), best[2]
        return None


def _candidates(
    tree: dict[int, Node],
    seen: set[Cell],
    cells: dict[Cell, int],
    at: dict[Cell, int],
    protected: set[int],
    taken: set[int],
) -> list[int]:
    """Roots worth trying: the present modules next to the cells a failed search reached and
    their ancestors (not the protected ones, not already taken), smallest subtree first."""
    out = set()
    for w in _walls(seen, cells, at):
        m: int | None = w
        while m is not None and m not in protected:
            if m not in taken:
                out.add(m)
            m = tree[m].parent
    size = {m: len(below(tree, m)) for m in out}
    return sorted(out, key=lambda m: (size[m], m))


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
