"""Parallel recruitment schedule: an assembly order for an organism's fixed tree and the
*holds* that make any parallel run of it formable.

In parallel recruitment every docked module calls on all its sides at once, so modules dock
in any order that puts parents first. A hold ``holds[m] = (k, ...)`` tells module ``m``'s
parent to call on ``m``'s side only once modules ``k, ...`` are docked. With the holds kept,
every order the runtime may produce (parents first, holds first) leaves each module's
approach path free when it docks, in the lattice model of ``compiler.formability``.

The order comes from greedy reverse peeling: from the complete organism, repeatedly remove a
leaf of the remaining tree whose approach state connects to open space with the remaining
modules as obstacles; the reverse of the removals is the assembly order. Removing a module
only frees space, so a leaf that can be removed stays removable, and the peeling finds an
order whenever one exists for the tree (if an order exists, the remaining module that comes
last in it is a removable leaf). Each module's *witness* is the set of cells its chosen
approach path needs free (the cells it drives through and the neighbourhoods of the cells it
turns in); a module docked later whose cell lies in it must wait for it. The holds kept are
the transitive reduction of those waits over the tree.
"""

from __future__ import annotations

import heapq
from collections.abc import Callable
from dataclasses import dataclass, field
from graphlib import CycleError, TopologicalSorter

from shapec.compiler.formability import (
    EXPLAINED,
    RECRUIT_MODES,
    Checker,
    Formability,
    Problem,
    preorder,
    sweep_of,
)
from shapec.compiler.ir import Module, Organism
from shapec.compiler.space import Space, Sweep
from shapec.lattice import DIRECTIONS, Cell


@dataclass(frozen=True)
class Schedule:
    """An assembly order (parents before children), the holds, and the problems (empty:
    formable; otherwise the modules no order can reach and what closes them in).

    ``holds[m]`` are the modules that must be docked before module ``m`` is recruited, sorted,
    only those not implied by the tree or by other holds. ``depth`` is the tree's depth (edges
    from the seed); ``critical_path`` the longest chain of dockings, each after its parent
    and its holds (``depth`` without holds).
    """

    order: tuple[int, ...]
    holds: dict[int, tuple[int, ...]]
    problems: tuple[Problem, ...] = ()
    depth: int = 0
    critical_path: int = 0
    #: the number of waits before the reduction (each later module in a witness)
    waits: int = field(default=0, compare=False)
    #: when no order exists: the modules (a subtree from the seed) left when the peeling
    #: stalled; each of its leaves is closed in by the others
    closed: tuple[int, ...] = ()
    #: lane pairs (``parallel_schedule(pairs=True)``): ``lanes[a] = ((m, q), ...)``: module
    #: ``a`` waits for ``m`` only while module ``q`` (the parent of ``m``'s other lane
    #: neighbour) is docked
    lanes: dict[int, tuple[tuple[int, int], ...]] = field(default_factory=dict, compare=False)

    @property
    def formable(self) -> bool:
        return not self.problems

    def holds_json(self) -> dict[str, list[int]]:
        """``{"17": [9, 12], ...}``: the holds with string keys, by module id."""
        return {str(m): list(h) for m, h in sorted(self.holds.items())}

    def to_json(self) -> dict:
        return {
            "formable": self.formable,
            "problems": [p.to_json() for p in self.problems],
            "holds": self.holds_json(),
            "depth": self.depth,
            "critical_path": self.critical_path,
        }


class _Peeler:
    """The peeling of one organism: a sweep that frees modules and the witness search."""

    def __init__(self, org: Organism, checker: Checker) -> None:
        self.org, self.checker = org, checker
        self.space = checker.space
        self.sweep = sweep_of(checker, org)
        self.ident = checker.ident(org)
        self.tin, self.tout = preorder(org)
        #: the module whose witness showed a state free of holds from there on (-1: none);
        #: it holds for that module's ancestors too, whose own subtree is larger
        self.zero_by = [-1] * (2 * self.space.n)
        #: preorder time of the module at each band cell (-1: none)
        self.at_tin = [-1 if k < 0 else self.tin[k] for k in self.ident]

    def witness(self, m: int) -> tuple[list[int], int]:
        """The modules docked after ``m`` (freed already) that ``m``'s cheapest approach path
        needs free, not counting ``m``'s own subtree, and how many they are. A cheapest path
        by Dijkstra: driving into such a module's cell costs 1, turning costs the number of
        them in the turn cell's neighbourhood; the search stops at a state that is open with
        every module docked, or from which a descendant's witness went on without holds."""
        sp, sweep = self.space, self.sweep
        docked, nb, far, at_tin = sweep.docked, sp.nb, sp.far, self.at_tin
        lo, hi = self.tin[m], self.tout[m]
        own = sweep.at[m]
        static, zero_by, tin = self.checker.static_open, self.zero_by, self.tin

        def cost(j: int) -> int:
            t = at_tin[j]
            return 1 if t >= 0 and not docked[j] and not lo <= t < hi else 0

        a, ax = sweep.goals[m]
        s0 = 2 * a + ax
        best = {s0: cost(a)}
        back: dict[int, int] = {s0: -1}
        heap = [(best[s0], s0)]
        cavities: set[int] = set()
        end = -1
        while heap:
            c, s = heapq.heappop(heap)
            if c > best[s]:
                continue
            z = zero_by[s]
            if static[s] or (z >= 0 and lo <= tin[z] < hi):
                end = s
                break
            i, sax = s >> 1, s & 1
            base = 4 * i
            nxt: list[tuple[int, int]] = []
            done = False
            for d in (sax, sax + 2):
                j = nb[base + d]
                if j >= 0:
                    if not docked[j] or j == own:
                        nxt.append((2 * j + sax, cost(j)))
                    continue
                comp = far[base + d]
                if comp == Space.OPEN:
                    done = True
                    break
                if comp not in cavities:
                    cavities.add(comp)
                    for k, e in sp.cavity_doors[comp]:
                        if not docked[k] or k == own:
                            nxt.append((2 * k + (e & 1), cost(k)))
            if done:
                end = s
                break
            turn = 0
            for j in nb[base : base + 4]:
                if j >= 0:
                    if docked[j] and j != own:
                        turn = -1
                        break
                    turn += cost(j)
            if turn >= 0:
                nxt.append((s ^ 1, turn))
            for t, w in nxt:
                if c + w < best.get(t, 1 << 60):
                    best[t] = c + w
                    back[t] = s
                    heapq.heappush(heap, (c + w, t))
        assert end >= 0, "witness asked for a module that cannot be reached"
        total = best[end]
        cells: set[int] = set()
        s = end
        while s >= 0:
            if best[s] == total:
                zero_by[s] = m  # no hold from here on
            p = back[s]
            if p >= 0 and p ^ 1 == s:  # a turn: the cell and its four neighbours
                i = s // 2
                cells.add(i)
                cells.update(j for j in nb[4 * i : 4 * i + 4] if j >= 0)
            else:
                cells.add(s // 2)
            s = p
        if total == 0:
            for t, c in best.items():
                if c == 0:
                    zero_by[t] = m
        found = sorted(self.ident[j] for j in cells if cost(j))
        return found, len(found)


def _reduce(
    org: Organism, order: tuple[int, ...], waits: dict[int, set[int]]
) -> dict[int, tuple[int, ...]]:
    """The transitive reduction of ``waits`` (module -> modules it waits for) together with
    the tree: a wait is dropped if another chain of parents and waits implies it."""
    n = len(org.modules)
    tin, tout = preorder(org)
    pos = [0] * n
    for p, m in enumerate(order):
        pos[m] = p
    parent = [-1 if m.parent is None else m.parent for m in org.modules]
    # Nearest ancestor-or-self with waits, to walk up the tree over modules without any.
    up = [-1] * n
    for m in order:
        if m != 0:
            q = parent[m]
            up[m] = q if waits.get(q) else up[q]

    def above(h: int, x: int) -> bool:
        return tin[h] <= tin[x] < tout[h]

    def reaches(h: int, x: int) -> bool:
        """Does a chain of parents and waits lead from ``h`` down to ``x``?"""
        todo, seen = [x], {x}
        while todo:
            y = todo.pop()
            if above(h, y):
                return True
            z = y if waits.get(y) else up[y]
            while z >= 0 and pos[z] > pos[h]:
                for s in waits[z]:
                    if s not in seen and pos[s] >= pos[h]:
                        seen.add(s)
                        todo.append(s)
                z = up[z]
        return False

    out: dict[int, tuple[int, ...]] = {}
    for m, hs in waits.items():
        preds = [parent[m], *hs]
        kept = [h for h in hs if not any(p != h and reaches(h, p) for p in preds)]
        if kept:
            out[m] = tuple(sorted(kept))
    return out


def _critical(org: Organism, order: tuple[int, ...], holds: dict[int, tuple[int, ...]]) -> int:
    """Dockings on the longest chain: each module after its parent and its holds (lane pairs,
    which may not bind, are not counted: ``shapec.formers.dam.holds.critical_path`` counts
    them as binding)."""
    finish = [0] * len(org.modules)
    for m in order[1:]:
        p = org.modules[m].parent
        assert p is not None
        finish[m] = 1 + max([finish[p], *(finish[h] for h in holds.get(m, ()))])
    return max(finish)


def _lane_waits(
    org: Organism, order: tuple[int, ...], waits: dict[int, set[int]], pairs: bool = False
) -> dict[int, list[tuple[int, int]]]:
    """Add to ``waits`` the waits that keep approach cells out of one-cell channels; with
    ``pairs``, return instead, where it is safe, *lane pairs*: waits that bind only while the
    other side may dock first.

    Module ``m``'s recruit ends its approach in ``m``'s approach cell, driving along the
    docking axis. When the two cells beside that cell (across the axis) are both docked, the
    recruit must come down a lane one robot wide: Flocking robots seldom enter one, and a
    beacon at its far end rarely finds a candidate (a 12 x 12 block filled such a lagging
    column at 25 s a cell against 8-10 s in the open). So the later of those two modules in
    ``order`` waits for ``m`` (when one comes after it): a column may lag its neighbours by
    one cell (a notch, which a square enters), never by two. In the block, where the later
    one is always the right one, no band of any width can fall behind both its sides.
    (Pairing the lanes instead, holding the neighbour at +1 or -1 by the parity of ``m``'s
    coordinate, lets a pair of columns fall behind as a two-wide band: gear, seed 0, stalled
    at 1,136 of 1,148 in one.)

    That fixed choice chains the columns: a column that lags holds the next one back, which
    holds the one after it back, and so on (a corner of a block is then filled along its
    diagonal one docking at a time). With ``pairs``, when both neighbours ``a`` and ``b``
    come after ``m`` in ``order`` (so that a wait of either on ``m`` keeps every wait pointing
    back in the order: no cycle, whichever binds), each waits for ``m`` only while the other's
    parent is docked: ``lanes[a]`` gets ``(m, parent of b)`` and ``lanes[b]`` ``(m, parent of
    a)``. Whichever side may call first calls; the other then finds the first's parent docked
    and waits for ``m``; a neighbour whose own neighbour lags does not wait on a module that
    waits itself, so a lag holds back one column, not all the columns after it. A pair in
    which one neighbour is a child of ``m`` needs no wait (it docks after ``m``).
    """
    pos = {m: p for p, m in enumerate(order)}
    at = {mod.cell: mod.id for mod in org.modules}
    lanes: dict[int, list[tuple[int, int]]] = {}
    found = [(mod.id, a, b) for mod in org.modules[1:] for a, b in [_lane_sides(org, mod, at)]
             if a is not None and b is not None]  # fmt: skip
    paired = _pairable(org, found, waits) if pairs else (lambda m, a, b: False)
    for m, a, b in found:
        pa, pb = org.modules[a].parent, org.modules[b].parent
        if pairs and m in (pa, pb):
            continue  # a child of m docks after it
        if pa is not None and pb is not None and paired(m, a, b):
            lanes.setdefault(a, []).append((m, pb))
            lanes.setdefault(b, []).append((m, pa))
            continue
        later = [k for k in (a, b) if pos[k] > pos[m]]
        if later:
            waits.setdefault(max(later, key=pos.__getitem__), set()).add(m)
    return lanes


def _lane_sides(org: Organism, mod: Module, at: dict[Cell, int]) -> tuple[int | None, int | None]:
    """The modules on the two cells beside ``mod``'s approach cell, across its docking axis."""
    out = (mod.heading + 2) % 4  # away from the parent: the approach cell's side
    ox, oy = DIRECTIONS[out]
    ax, ay = mod.cell[0] + ox, mod.cell[1] + oy
    (dx1, dy1), (dx2, dy2) = DIRECTIONS[out ^ 1], DIRECTIONS[out ^ 3]
    return at.get((ax + dx1, ay + dy1)), at.get((ax + dx2, ay + dy2))


def _pairable(
    org: Organism, found: list[tuple[int, int, int]], waits: dict[int, set[int]]
) -> Callable[[int, int, int], bool]:
    """Which lanes ``(m, a, b)`` may be lane pairs: all of them when the tree, the waits and
    both waits of every lane on ``m`` form no cycle (then no choice the runtime makes can wait
    in a cycle), else those whose two sides come after ``m`` in a topological order of the
    tree and the waits (every wait then points back in it)."""
    after: dict[int, set[int]] = {mod.id: set(waits.get(mod.id, ())) for mod in org.modules}
    for mod in org.modules[1:]:
        assert mod.parent is not None
        after[mod.id].add(mod.parent)
    both = {k: set(v) for k, v in after.items()}
    for m, a, b in found:
        both[a].add(m)
        both[b].add(m)
    try:
        TopologicalSorter(both).prepare()
        return lambda m, a, b: True
    except CycleError:
        pass
    rank = {m: k for k, m in enumerate(TopologicalSorter(after).static_order())}
    return lambda m, a, b: min(rank[a], rank[b]) > rank[m]


def _docked_but(sweep: Sweep, m: int) -> Callable[[int], bool]:
    """``free(cell index)`` with the sweep's docked modules but ``m`` as obstacles."""
    own = sweep.at[m]
    return lambda j: not sweep.docked[j] or j == own


#: Which removable leaf the peeling takes first: ``deepest`` (then the fewest waits) or
#: ``fewest`` (the fewest waits, then the deepest); ties go to the highest id.
FIRST: tuple[str, ...] = ("deepest", "fewest")


def parallel_schedule(
    org: Organism,
    checker: Checker | None = None,
    first: str = "deepest",
    lanes: bool = True,
    pairs: bool = False,
) -> Schedule:
    """An assembly order and holds for parallel recruitment of ``org``'s tree; ``problems``
    names the modules left closed in when no order exists (exact for the lattice model).

    Among the leaves that can be removed, the peeling takes first the deepest (it docks
    last), then the one whose witness makes the fewest later modules wait, then the highest
    id: modules then dock roughly in the order parallel recruitment reaches them anyway, and
    few holds lengthen the critical path. With ``lanes`` (the default) a formable schedule
    also keeps every approach cell out of one-cell channels (``_lane_waits``); with ``pairs``
    too, by lane pairs where they are safe (``Schedule.lanes``; the DAM runtime's
    ``--param lane_pairs=on``).
    """
    checker = checker or Checker(org)
    peel = _Peeler(org, checker)
    sweep = peel.sweep
    n = len(org.modules)
    depth = [0] * n
    for mod in org.modules[1:]:
        assert mod.parent is not None
        depth[mod.id] = depth[mod.parent] + 1
    left = [len(c) for c in org.children]
    if first not in FIRST:
        raise ValueError(f"first must be one of {FIRST}, not {first!r}")
    deepest = first == "deepest"
    heap: list[tuple[int, int, int, int]] = []  # (key, key, -id, holds it needs)
    cached: dict[int, tuple[int, list[int]]] = {}  # module -> (removals seen, witness)
    # Leaves that cannot be removed yet, and what could change that: a join of one of the
    # roots their test looked at, or a cell freed within two steps of theirs.
    stuck: set[int] = set()
    waiting: dict[int, set[int]] = {}
    stuck_at: dict[int, int] = {}
    nb = checker.space.nb

    def consider(m: int) -> None:
        if sweep.reachable_if_freed(m):
            found, c = peel.witness(m)
            cached[m] = (len(removed), found)
            heapq.heappush(heap, (-depth[m], c, -m, c) if deepest else (c, -depth[m], -m, c))
            return
        stuck.add(m)
        stuck_at[sweep.at[m]] = m
        for r in sweep.roots_if_freed(m):
            waiting.setdefault(r, set()).add(m)

    removed: list[int] = []
    waits: dict[int, set[int]] = {}
    for m in range(1, n):
        if not left[m]:
            consider(m)
    while heap:
        _, _, neg, c = heapq.heappop(heap)
        m = -neg
        stamp, found = cached.pop(m)
        if c and stamp != len(removed):
            found, _ = peel.witness(m)  # cheaper now, if anything
        for k in found:
            waits.setdefault(k, set()).add(m)
        removed.append(m)
        gone = sweep.free(m)
        p = org.modules[m].parent
        assert p is not None
        left[p] -= 1
        if p != 0 and not left[p]:
            consider(p)
        if not stuck:
            continue
        wake: set[int] = set()
        for r in gone:
            wake |= waiting.pop(r, set())
        i = sweep.at[m]
        ring = {j for j in nb[4 * i : 4 * i + 4] if j >= 0}
        for j in list(ring):
            ring.update(k for k in nb[4 * j : 4 * j + 4] if k >= 0)
        wake.update(stuck_at[j] for j in ring if j in stuck_at)
        for s in sorted(wake & stuck):
            stuck.discard(s)
            del stuck_at[sweep.at[s]]
            consider(s)
    done = set(removed)
    rest = [m for m in range(n) if m not in done]  # ids put parents first
    order = (*rest, *reversed(removed))
    problems: tuple[Problem, ...] = ()
    if len(rest) > 1:
        problems = tuple(
            checker.explain(org, m, _docked_but(sweep, m), peel.ident, brief=k >= EXPLAINED)
            for k, m in enumerate(sorted(stuck))
        )
    pairs_of: dict[int, list[tuple[int, int]]] = {}
    if lanes and not problems:
        pairs_of = _lane_waits(org, order, waits, pairs)
    holds = _reduce(org, order, waits)
    lane_pairs = {m: tuple(sorted(set(v))) for m, v in sorted(pairs_of.items())}
    return Schedule(
        order=order,
        holds=holds,
        problems=problems,
        depth=max(depth),
        critical_path=_critical(org, order, holds),
        waits=sum(len(v) for v in waits.values()),
        lanes=lane_pairs,
        closed=tuple(rest) if problems else (),
    )


def check(org: Organism, recruit: str = "sequential") -> Formability:
    """Is every module of ``org`` reachable when it is recruited (``recruit`` mode)? In
    parallel recruitment: does an assembly order with holds exist (``parallel_schedule``)?"""
    if recruit not in RECRUIT_MODES:
        raise ValueError(f"recruit must be one of {RECRUIT_MODES}, not {recruit!r}")
    checker = Checker(org)
    if recruit == "parallel":
        return Formability(recruit, parallel_schedule(org, checker).problems)
    return checker.check(org, recruit)
