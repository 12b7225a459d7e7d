"""Exact formability of a drawing: a spanning tree and an assembly order in which every
module stays reachable, or a proof that there is none (the lattice model of
``compiler.formability``: docking is a last straight move from the approach cell, the cell
beyond the module away from its parent; a square turns only where no edge neighbour is
docked).

Parallel recruitment (what the DAM former uses above ``parallel_above`` modules): modules
dock in any order that puts parents first, and the holds of ``compiler.schedule`` keep the
order it finds, so a drawing is formable exactly when its cells have an order, the seed
first, each cell next to an earlier one (its parent), in which each cell's approach state
connects to open space with the earlier cells docked. ``decide`` searches for one
backwards (reverse peeling): from the whole drawing it removes a cell whose removal keeps
the rest connected and that has a neighbour left to dock to; a complete peeling reversed
is such an order, and its valid parents give the tree (the shallowest, ``_tree``).

Why the search is exact: removing a cell only frees space, so a removable cell of degree
one (one neighbour left) can always go first without loss (no path runs through it and it
can be nobody's parent: a solution from the larger set, with it moved to the front, is one
from the smaller). Only removals of cells of degree two or more are choices. The search
takes the farthest removable cell first and, when it stalls, backtracks over those choices
depth first, remembering the states that failed (by a 128-bit Zobrist hash); each stall's
closed-in cells are also tried as a proof that no order exists (``_Proof``). A drawing whose
graph is a tree (a spiral, an H-tree, a comb) has no choices at all. After a quarter of its
runs the search peels in shuffled (seeded) orders instead, and after ``MAX_RUNS`` runs, or
``RUN_WORK`` cells' worth, it says the question is undecided.

Sequential recruitment (the token, 10 modules or fewer): ``decide_sequential`` tries every
tree and every order a token can carry (a holder recruits its sides one at a time, then
passes the token to each child in turn), which is small at that size.
"""

from __future__ import annotations

import heapq
import random
from collections import deque
from collections.abc import Callable, Collection, Iterable, Sequence
from dataclasses import dataclass, field

from shapec.compiler.formability import Space, Sweep, approach_path, static_union
from shapec.lattice import DIRECTIONS, Cell, edge_runs, ring_of

#: Greedy runs (a run starts at the root or at a branch point) before the search gives up:
#: at most ``MAX_RUNS``, and at most ``RUN_WORK`` cells peeled in all (a few seconds); the
#: first quarter backtracks depth first, the rest peel in shuffled orders.
MAX_RUNS = 400
RUN_WORK = 20_000
#: Cells farther apart than this (steps) are not tested for closing each other in (the
#: proof only uses the relations it tests, so it stays sound).
PAIR_REACH = 6
#: Largest drawing ``decide_sequential`` searches exhaustively.
SEQUENTIAL_MAX = 12
_RING24 = tuple((dx, dy) for dy in range(-2, 3) for dx in range(-2, 3) if dx or dy)
@dataclass(frozen=True)
class Conflict:
    """The smallest set of cells found that no order can satisfy, and why."""

    cells: tuple[Cell, ...]
    #: "face" (two cells across one empty cell), "mutual", "closed" (the first cell by the
    #: rest), "enclosed" (closed in by its surroundings), "cut"
    kind: str


@dataclass(frozen=True)
class Decision:
    """Whether the drawing is formable from ``seed`` (None: the search gave up).

    When formable: ``order`` is an assembly order (cells, the seed first), ``parent`` each
    cell's parent and ``depth`` the tree's depth. Otherwise ``conflict`` names the cells
    that close each other in and ``left`` the cells still docked where the peeling stalled
    (fewer is nearer to formable).
    """

    seed: Cell
    formable: bool | None
    order: tuple[Cell, ...] = ()
    parent: dict[Cell, Cell] = field(default_factory=dict)
    depth: int = 0
    conflict: Conflict | None = None
    left: int = 0
    runs: int = 0


def _step(c: Cell, d: int) -> Cell:
    return (c[0] + DIRECTIONS[d][0], c[1] + DIRECTIONS[d][1])


class DrawingSpace:
    """The lattice around a drawing's cells, built once and shared by every seed and state
    the search tries (indices: position in ``cells``)."""

    def __init__(self, cells: Iterable[Cell]) -> None:
        self.cells: list[Cell] = sorted(cells, key=lambda c: (-c[1], c[0]))
        self.number = {c: k for k, c in enumerate(self.cells)}
        self.space = Space(self.cells)
        self.static, _ = static_union(self.space)
        number, index = self.number, self.space.index
        #: (direction from the cell, neighbour index) for each drawn neighbour
        self.nbrs: list[list[tuple[int, int]]] = []
        #: the approach state (band cell, axis) of cell k docking to its neighbour in direction e
        self.goal: list[list[tuple[int, int]]] = []
        #: the 8 cells around each cell, clockwise from north (-1: not drawn)
        self.ring: list[list[int]] = []
        for c in self.cells:
            self.nbrs.append([(e, number[n]) for e in range(4) if (n := _step(c, e)) in number])
            self.goal.append([(index[_step(c, (e + 2) % 4)], e & 1) for e in range(4)])
            self.ring.append([number.get(r, -1) for r in ring_of(c)])
        rng = random.Random(0x5EED)
        self.zobrist = [rng.getrandbits(128) for _ in self.cells]

    def distances(self, seed: int) -> list[int]:
        """Steps through the drawing from ``seed`` (-1: not connected)."""
        dist = [-1] * len(self.cells)
        dist[seed] = 0
        queue = deque([seed])
        while queue:
            k = queue.popleft()
            for _, n in self.nbrs[k]:
                if dist[n] < 0:
                    dist[n] = dist[k] + 1
                    queue.append(n)
        return dist


class _Run:
    """One greedy peeling from a state (the drawing minus ``prefix``), with its sweep."""

    def __init__(self, ds: DrawingSpace, seed: int, dist: list[int], prefix: Sequence[int]) -> None:
        self.ds, self.seed, self.dist = ds, seed, dist
        n = len(ds.cells)
        self.sweep = Sweep(ds.space, ds.static, ds.cells)
        self.left = bytearray(b"\x01") * n
        self.deg = [len(nb) for nb in ds.nbrs]
        self.count = n
        self.hash = 0
        self.removed: list[int] = []
        self.parents: list[list[int]] = []  # valid parents of each removed cell, same order
        for k in prefix:
            self._remove(k, [])

    # ------------------------------------------------------------------ tests
    def parents_of(self, k: int) -> list[int]:
        """The neighbours left that cell ``k`` could dock to last (reachable approach)."""
        ds, sweep, left = self.ds, self.sweep, self.left
        at = sweep.at[k]
        goal = ds.goal[k]
        return [p for e, p in ds.nbrs[k] if left[p] and sweep.open_if_freed(at, goal[e])]

    def roots(self, k: int) -> list[int]:
        """The union-find roots ``parents_of(k)`` looks at (it changes only if one of them is
        joined, or a cell within two steps of ``k`` goes)."""
        ds, sweep = self.ds, self.sweep
        find = sweep.find
        out = [find(sweep.base + Space.OPEN)]
        for e, p in ds.nbrs[k]:
            if self.left[p]:
                j, ax = ds.goal[k][e]
                out.append(find(2 * j + ax))
        for a, b in sweep._new_edges(sweep.at[k]):
            out += (find(a), find(b))
        return out

    def stays_connected(self, k: int) -> bool:
        """Is the drawing left without ``k`` still connected? A look at the 8 cells around
        it first; else searches from its neighbours, grown in turn, until they meet (the
        smaller side is exhausted first when they do not)."""
        left = self.left
        near = [n for _, n in self.ds.nbrs[k] if left[n]]
        if len(near) <= 1:
            return True
        inside = [j >= 0 and bool(left[j]) for j in self.ds.ring[k]]
        if not all(inside) and edge_runs(inside) <= 1:
            return True
        return self._joined(k, near)

    def _joined(self, k: int, near: list[int]) -> bool:
        nbrs, left = self.ds.nbrs, self.left
        label = {k: -1}
        group = list(range(len(near)))  # union-find over the searches

        def top(g: int) -> int:
            while group[g] != g:
                g = group[g]
            return g

        queues = []
        for g, s in enumerate(near):
            label[s] = g
            queues.append(deque([s]))
        groups = len(near)
        while True:
            active = False
            for g, q in enumerate(queues):
                if not q:
                    continue
                active = True
                a = q.popleft()
                for _, b in nbrs[a]:
                    if not left[b]:
                        continue
                    h = label.get(b)
                    if h is None:
                        label[b] = g
                        q.append(b)
                    elif h >= 0 and top(h) != top(g):
                        group[top(h)] = top(g)
                        groups -= 1
                        if groups == 1:
                            return True
                if not q and all(not queues[o] for o in range(len(queues)) if top(o) == top(g)):
                    return False  # one side is exhausted without meeting the others
            if not active:
                return groups == 1

    def safe(self, k: int) -> bool:
        return self.deg[k] == 1

    # ------------------------------------------------------------------ moves
    def _remove(self, k: int, parents: list[int]) -> list[int]:
        self.left[k] = 0
        self.count -= 1
        self.hash ^= self.ds.zobrist[k]
        for _, n in self.ds.nbrs[k]:
            self.deg[n] -= 1
        self.removed.append(k)
        self.parents.append(parents)
        return self.sweep.free(k)

    def key(self, k: int) -> tuple[int, int, int]:
        return (0 if self.safe(k) else 1, -self.dist[k], k)

    def candidates(self) -> list[int]:
        """Every cell that can go now, by priority (for a branch point)."""
        out = [
            k
            for k in range(len(self.ds.cells))
            if self.left[k] and k != self.seed and self.parents_of(k) and self.stays_connected(k)
        ]
        return sorted(out, key=self.key)


    def peel(self, failed: set[int], first: int | None = None) -> tuple[str, list[int]]:
        """Peel greedily, after removing ``first`` (a choice made by the caller). Returns
        "done", "stall" or "failed" (it met a state known to fail) and the positions in
        ``removed`` of the choices it made (removals of cells of degree two or more)."""
        ds = self.ds
        number = ds.number
        stuck: set[int] = set()
        waiting: dict[int, set[int]] = {}
        if first is not None:
            self._remove(first, self.parents_of(first))
        heap = [(self.key(k), k) for k in range(len(ds.cells)) if self.left[k] and k != self.seed]
        heapq.heapify(heap)
        branches: list[int] = []
        while self.count > 1:
            if not heap:
                return ("failed" if self.hash in failed else "stall"), branches
            key, k = heapq.heappop(heap)
            if not self.left[k] or k in stuck or key != self.key(k):
                continue
            parents = self.parents_of(k)
            if not parents or not self.stays_connected(k):
                stuck.add(k)
                for r in self.roots(k):
                    waiting.setdefault(r, set()).add(k)
                continue
            if not self.safe(k):
                if self.hash in failed:
                    return "failed", branches
                branches.append(len(self.removed))
            gone = self._remove(k, parents)
            for _, j in ds.nbrs[k]:
                if self.left[j] and j != self.seed and j not in stuck:
                    heapq.heappush(heap, (self.key(j), j))
            if not stuck:
                continue
            wake: set[int] = set()
            for r in gone:
                wake |= waiting.pop(r, set())
            x, y = ds.cells[k]
            for dx, dy in _RING24:  # a cell within two steps went
                j = number.get((x + dx, y + dy), -1)
                if j in stuck:
                    wake.add(j)
            for j in wake & stuck:
                if self.left[j]:
                    stuck.discard(j)
                    heapq.heappush(heap, (self.key(j), j))
        return "done", branches


def decide(
    cells: Collection[Cell] | DrawingSpace, seed: Cell, max_runs: int | None = None
) -> Decision:
    """Is the drawing formable from ``seed`` in parallel recruitment? Exact for the lattice
    model within ``max_runs`` greedy runs (else ``formable`` is None; by default as many as
    ``RUN_WORK`` cells allow, between 8 and ``MAX_RUNS``). The cells must be connected."""
    ds = cells if isinstance(cells, DrawingSpace) else DrawingSpace(cells)
    if max_runs is None:
        max_runs = max(8, min(MAX_RUNS, RUN_WORK // len(ds.cells)))
    s = ds.number[seed]
    if len(ds.cells) == 1:
        return Decision(seed, True, (seed,), {}, 0, left=1, runs=1)
    dist = ds.distances(s)
    failed: set[int] = set()
    stack: list[list] = []  # branch points: [position in the log, other choices, next]
    run = _Run(ds, s, dist, ())
    outcome, branches = run.peel(failed)
    first_stall: _Run | None = None
    tried: set[int] = set()  # suspects a proof for the whole drawing was tried on
    runs = 1
    while True:
        stack.extend([b, None, 0] for b in branches)
        log = run.removed
        if outcome == "done":
            return _formable(ds, s, run, runs)
        if first_stall is None:
            first_stall = run
        # Each stall points at cells that may contradict each other for the whole drawing;
        # the same cells then prune the states the search backs up to.
        found = _suspects(ds, s, run)
        if set(found) - tried:
            tried.update(found)
            proof = _prove(ds, s, found)
            if proof is not None:
                return Decision(ds.cells[s], False, conflict=proof, left=run.count, runs=runs)
        failed.add(run.hash)
        while True:  # back to the latest branch point with a choice left
            if not stack:
                return _infeasible(ds, s, first_stall, runs, exhausted=True)
            if runs >= max_runs // 4:  # depth first thrashes: peelings in shuffled orders
                return _restarts(ds, s, dist, first_stall, runs, max_runs)
            entry = stack[-1]
            pos, choices, i = entry
            base = _Run(ds, s, dist, log[:pos])
            runs += 1
            if choices is None:
                choices = entry[1] = [c for c in base.candidates() if c != log[pos]]
            if i >= len(choices) or base.hash in failed:
                failed.add(base.hash)
                stack.pop()
                continue
            entry[2] = i + 1
            run = base
            outcome, branches = run.peel(failed, first=choices[i])
            break


class _Shuffled(_Run):
    """A peeling whose priority among cells of degree two or more is shuffled (``noise``,
    a share ``mix`` of it against the distance from the seed)."""

    noise: list[float]
    mix: float

    def key(self, k: int) -> tuple[int, float, int]:  # type: ignore[override]
        if self.safe(k):
            return (0, -self.dist[k], k)
        return (1, (1 - self.mix) * -self.dist[k] + self.mix * 50 * self.noise[k], k)


def _restarts(
    ds: DrawingSpace, s: int, dist: list[int], stall: _Run | None, runs: int, max_runs: int
) -> Decision:
    """Greedy peelings in shuffled orders (seeded: the same drawing, the same answer) until
    one finishes or the runs are spent (then undecided)."""
    rng = random.Random(len(ds.cells) * 7919 + s)
    failed: set[int] = set()
    while runs < max_runs:
        run = _Shuffled(ds, s, dist, ())
        run.noise = [rng.random() for _ in ds.cells]
        run.mix = (0.25, 0.6, 1.0)[runs % 3]
        runs += 1
        outcome, _ = run.peel(failed)
        if outcome == "done":
            return _formable(ds, s, run, runs)
    return _infeasible(ds, s, stall, runs, exhausted=False)


def _formable(ds: DrawingSpace, s: int, run: _Run, runs: int) -> Decision:
    """The decision for a complete peeling: its order, and the shallowest tree it allows
    (each cell's parent the shallowest of those it could dock to at its turn)."""
    cells = ds.cells
    order = [s, *reversed(run.removed)]
    options = dict(zip(run.removed, run.parents, strict=True))
    depth = {s: 0}
    parent: dict[Cell, Cell] = {}
    for k in order[1:]:
        p = min(options[k], key=lambda q: (depth[q], q))
        depth[k] = depth[p] + 1
        parent[cells[k]] = cells[p]
    return Decision(
        cells[s],
        True,
        tuple(cells[k] for k in order),
        parent,
        max(depth.values()),
        left=1,
        runs=runs,
    )


def _infeasible(
    ds: DrawingSpace, s: int, stall: _Run | None, runs: int, exhausted: bool
) -> Decision:
    assert stall is not None
    return Decision(
        ds.cells[s],
        False if exhausted else None,
        conflict=_explain(stall),
        left=stall.count,
        runs=runs,
    )


def _suspects(ds: DrawingSpace, s: int, stall: _Run, most: int = 40) -> list[int]:
    """The cells closed in where a peeling stalled (farthest first) and the cells that close
    them in: where to look for a contradiction."""
    closed = [
        k for k in range(len(ds.cells)) if stall.left[k] and k != s and not stall.parents_of(k)
    ]
    closed.sort(key=lambda k: -stall.dist[k])
    cells: list[int] = []
    for k in closed:
        for c in (k, *_blockers(stall, k)):
            if c not in cells and c != s:
                cells.append(c)
        if len(cells) >= most:
            break
    return cells[:most]


def _prove(
    ds: DrawingSpace, s: int, suspects: Sequence[int], left: bytearray | None = None
) -> Conflict | None:
    """A contradiction among ``suspects`` for the drawing (or for the state of the cells
    ``left``: a proof that it cannot be peeled down to the seed), or None."""
    left = left if left is not None else bytearray(b"\x01") * len(ds.cells)
    found = _Proof(ds, left, s).cycle([c for c in suspects if left[c]])
    if found is None:
        return None
    ks, kind = found
    pts = tuple(ds.cells[k] for k in ks)
    if kind == "pair":
        (ax, ay), (bx, by) = pts
        line = ax == bx or ay == by
        kind = "face" if line and abs(ax - bx) + abs(ay - by) == 2 else "mutual"
    return Conflict(pts, kind)


def _blockers(run: _Run, k: int) -> list[int]:
    """The cells left whose absence alone would let a square dock cell ``k`` to one of its
    neighbours left: the cell in an approach cell, else cells next to the region a square
    can reach (each tried alone)."""
    ds, sweep = run.ds, run.sweep
    sp = ds.space
    own = sweep.at[k]
    cell_of = {sweep.at[j]: j for j in range(len(ds.cells))}
    out: list[int] = []
    for e, p in ds.nbrs[k]:
        if not run.left[p]:
            continue
        j, ax = ds.goal[k][e]
        if sweep.docked[j]:
            out.append(cell_of[j])
            continue

        def free(i: int) -> bool:
            return not sweep.docked[i] or i == own

        _, seen = sp.search((j, ax), free, cap=20_000)
        walls = sorted(
            {
                cell_of[i]
                for st in seen
                for i in sp.nb[4 * (st // 2) : 4 * (st // 2) + 4]
                if i >= 0 and not free(i) and cell_of[i] != p
            },
            key=lambda w: run.dist[w],
        )
        for w in walls[:8]:
            wi = sweep.at[w]
            if sp.search((j, ax), lambda i, wi=wi: i == wi or free(i), cap=20_000)[0]:
                out.append(w)
    return sorted(set(out))


def _explain(run: _Run) -> Conflict:
    """The smallest conflict at a stalled peeling: two cells that each close the other in
    (facing each other across one empty cell, or one in the other's approach cell), else
    the cell closed in by the fewest cells, with them."""
    ds = run.ds
    cells = ds.cells
    closed = [
        k
        for k in range(len(cells))
        if run.left[k] and k != run.seed and not run.parents_of(k)
    ]
    if not closed:  # every cell left is needed to connect another: cannot happen
        rest = [cells[k] for k in range(len(cells)) if run.left[k]]
        return Conflict(tuple(rest), "cut")
    blockers = {k: _blockers(run, k) for k in closed[:60]}
    for k, bs in blockers.items():
        for b in bs:
            if b in blockers and k in blockers[b]:
                a, c = cells[k], cells[b]
                gap = abs(a[0] - c[0]) + abs(a[1] - c[1]) == 2 and (a[0] == c[0] or a[1] == c[1])
                return Conflict((a, c), "face" if gap else "mutual")
    k = min(blockers, key=lambda q: (len(blockers[q]) or 99, run.dist[q]))
    kind = "closed" if blockers[k] else "enclosed"
    return Conflict((cells[k], *(cells[b] for b in blockers[k])), kind)


def describe(conflict: Conflict, name: Callable[[Cell], str]) -> str:
    """The conflict as a sentence, cells named by ``name``."""
    cells = [name(c) for c in conflict.cells]
    if conflict.kind == "face":
        return (
            f"the modules at {cells[0]} and {cells[1]} face each other across one empty cell: "
            "each needs the other's cell free for its straight-in approach"
        )
    if conflict.kind == "mutual":
        return f"the modules at {cells[0]} and {cells[1]} each close the other in"
    if conflict.kind == "closed":
        rest = ", ".join(cells[1:5]) + (f" and {len(cells) - 5} more" if len(cells) > 5 else "")
        return (
            f"the module at {cells[0]} cannot be reached once the module"
            f"{'s' if len(cells) > 2 else ''} at {rest} {'are' if len(cells) > 2 else 'is'} "
            "docked, and no order docks it first"
        )
    if conflict.kind == "cycle":
        return (
            f"the modules at {', '.join(cells)} must each dock before the next and the last "
            "before the first"
        )
    if conflict.kind == "enclosed":
        return f"the module at {cells[0]} is closed in by the modules around it in every order"
    return f"the modules at {', '.join(cells[:4])} cannot be peeled"


def decide_sequential(cells: Collection[Cell], seed: Cell) -> Decision:
    """Sequential (token) recruitment of a small drawing: every tree and every order a token
    can carry, searched exhaustively (up to ``SEQUENTIAL_MAX`` cells). ``order`` is the
    recruitment order; a holder's children are recruited in it one after the other."""
    drawn = set(cells)
    if len(drawn) > SEQUENTIAL_MAX:
        raise ValueError(f"decide_sequential searches at most {SEQUENTIAL_MAX} cells")
    memo: dict[tuple[Cell, frozenset[Cell]], list[tuple[frozenset[Cell], tuple]]] = {}

    def reach(docked: frozenset[Cell], c: Cell, p: Cell) -> bool:
        d = DIRECTIONS.index((p[0] - c[0], p[1] - c[1]))
        return approach_path(docked, c, d) is not None

    def grow(k: Cell, docked: frozenset[Cell]) -> list[tuple[frozenset[Cell], tuple]]:
        """Every (docked set, recruitment log) after ``k`` holds the token: it recruits an
        ordered set of its free neighbours, then hands each the token in turn."""
        key = (k, docked)
        if key in memo:
            return memo[key]
        free = [n for e in range(4) if (n := _step(k, e)) in drawn and n not in docked]
        out: list[tuple[frozenset[Cell], tuple]] = []
        seen: set[frozenset[Cell]] = set()

        def recruit(now: frozenset[Cell], kids: tuple[Cell, ...]) -> None:
            hand(now, kids, 0, ())
            for n in free:
                if n not in now and n not in kids and reach(now, n, k):
                    recruit(now | {n}, (*kids, n))

        def hand(now: frozenset[Cell], kids: tuple[Cell, ...], i: int, log: tuple) -> None:
            if i == len(kids):
                if now not in seen:
                    seen.add(now)
                    out.append((now, ((k, kids), *log)))
                return
            for after, sub in grow(kids[i], now):
                hand(after, kids, i + 1, (*log, *sub))

        recruit(docked, ())
        memo[key] = out
        return out

    for docked, log in grow(seed, frozenset([seed])):
        if docked == drawn:
            order = [seed]
            parent: dict[Cell, Cell] = {}
            for holder, kids in log:
                for c in kids:
                    parent[c] = holder
            # Recruitment order: a holder's kids in turn, then the token goes depth first.
            children = dict(log)
            stack = [seed]
            while stack:
                k = stack.pop()
                order.extend(children.get(k, ()))
                stack.extend(reversed(children.get(k, ())))
            depth = {seed: 0}
            for c in order[1:]:
                depth[c] = depth[parent[c]] + 1
            return Decision(seed, True, tuple(order), parent, max(depth.values()), left=1)
    return Decision(seed, False, left=len(drawn))


def _dominators(ds: DrawingSpace, left: bytearray, s: int) -> list[list[int]]:
    """For each cell left, the cells left on every path from the seed to it (the cut cells
    between them: block-cut tree ancestors), by an iterative Tarjan search from the seed."""
    n = len(ds.cells)
    disc, low, up = [-1] * n, [0] * n, [-1] * n
    order: list[int] = []
    disc[s] = low[s] = 0
    order.append(s)
    stack = [(s, iter(ds.nbrs[s]))]
    t = 1
    while stack:
        v, it = stack[-1]
        for _, w in it:
            if not left[w]:
                continue
            if disc[w] < 0:
                disc[w] = low[w] = t
                t += 1
                up[w] = v
                order.append(w)
                stack.append((w, iter(ds.nbrs[w])))
                break
            if w != up[v]:
                low[v] = min(low[v], disc[w])
        else:
            stack.pop()
            if stack:
                u = stack[-1][0]
                low[u] = min(low[u], low[v])
    # v separates its DFS subtree from the seed when a child w has low[w] >= disc[v].
    dom: list[list[int]] = [[] for _ in range(n)]
    for w in order[1:]:
        v = up[w]
        if v == s:
            dom[w] = []
        elif low[w] >= disc[v]:
            dom[w] = [*dom[v], v]
        else:
            dom[w] = dom[v]
    return dom


class _Proof:
    """Sound reasons why no order exists from a state (the cells ``left``): a cell that no
    order can dock, or a cycle of cells each of which must dock before the next.

    When cell ``x`` docks to a neighbour ``p``, at least ``p`` and the cells on every path
    from the seed to ``p`` are docked; if ``y`` is docked too, so are the cells on every
    path to ``y``. ``x`` is *dead* if no ``p`` lets a square in with only those docked;
    ``x`` must dock before ``y`` if no ``p`` lets it in with ``y``'s share docked as well;
    and a cell on every path to ``x`` docks before ``x``. A cycle in "docks before" is a
    contradiction."""

    def __init__(self, ds: DrawingSpace, left: bytearray, s: int) -> None:
        self.ds, self.left, self.s = ds, left, s
        self.dom = _dominators(ds, left, s)
        self.at = [ds.space.index[c] for c in ds.cells]

    def _reach(self, x: int, e: int, blocked: set[int]) -> bool:
        sp = self.ds.space
        j, ax = self.ds.goal[x][e]
        if j in blocked:
            return False
        return sp.search((j, ax), lambda i: i not in blocked, cap=200_000)[0]

    def _share(self, k: int) -> set[int]:
        return {self.at[k], *(self.at[d] for d in self.dom[k])}

    def docks(self, x: int, y: int | None = None) -> bool:
        """Can ``x`` dock with only the forced cells docked (and ``y`` with its share)?"""
        extra = self._share(y) if y is not None else set()
        if y is not None and x in self.dom[y]:
            extra.discard(self.at[x])
        for e, p in self.ds.nbrs[x]:
            if not self.left[p] or x in self.dom[p] or (y is not None and x == y):
                continue
            if self._reach(x, e, self._share(p) | extra):
                return True
        return False

    def cycle(self, cells: Sequence[int]) -> tuple[list[int], str] | None:
        """The shortest contradiction among ``cells``: [x] (dead), or a cycle x -> y ...
        (each must dock before the next, the last before x)."""
        for x in cells:
            if not self.docks(x):
                return [x], "enclosed"
        before: dict[int, set[int]] = {x: set() for x in cells}
        pts = self.ds.cells
        for x in cells:
            for y in cells:
                if x == y:
                    continue
                if x in self.dom[y]:
                    before[x].add(y)  # x is on every path to y
                    continue
                near = abs(pts[x][0] - pts[y][0]) + abs(pts[x][1] - pts[y][1]) <= PAIR_REACH
                if near and not self.docks(x, y):  # far cells seldom close each other in
                    before[x].add(y)
        for x in cells:
            for y in before[x]:
                if x in before[y]:
                    return [x, y], "pair"
        for x in cells:  # longer cycles: breadth first from each cell
            back = {x: -1}
            queue = deque([x])
            while queue:
                a = queue.popleft()
                for b in before[a]:
                    if b == x:
                        path = [a]
                        while back[path[-1]] != -1:
                            path.append(back[path[-1]])
                        return path[::-1], "cycle"
                    if b not in back:
                        back[b] = a
                        queue.append(b)
        return None


#: Seed cells ``shallowest`` may try: at most this many, and at most ``SEED_WORK`` cells
#: in all (a drawing of 1,000 cells gets 24 tries, one of 100,000 gets 1).
SEED_TRIES = 24
SEED_WORK = 60_000
ENDS = 8
#: Greedy runs the decision from each seed but the central one may take.
OTHER_RUNS = 40


def shallowest(ds: DrawingSpace, central: Cell, max_runs: int | None = None) -> Decision:
    """The decision from the seed whose formable tree is shallowest, among ``central`` (the
    import's central cell), the cells of least eccentricity near it and the ends of the
    drawing (cells with one neighbour; a spiral forms only from its inner end). The central
    cell stays unless another is strictly shallower or it is not formable."""
    n = len(ds.cells)
    tries = max(1, min(SEED_TRIES, SEED_WORK // max(n, 1)))
    first = decide(ds, central, max_runs)
    if tries == 1:
        return first
    cx = sum(c[0] for c in ds.cells) / n
    cy = sum(c[1] for c in ds.cells) / n

    def near(c: Cell) -> float:
        return (c[0] - cx) ** 2 + (c[1] - cy) ** 2

    ends = sorted((c for k, c in enumerate(ds.cells) if len(ds.nbrs[k]) == 1), key=near)
    middle = sorted(ds.cells, key=near)
    pool: list[Cell] = []
    for c in [*ends[:ENDS], *middle]:
        if c != central and c not in pool:
            pool.append(c)
        if len(pool) >= tries - 1:
            break
    ecc = {c: max(ds.distances(ds.number[c])) for c in pool}
    best = first if first.formable else None
    for c in sorted(pool, key=lambda c: (ecc[c], near(c), c)):
        if best is not None and ecc[c] >= best.depth:
            break  # no tree from c is shallower than its eccentricity
        got = decide(ds, c, min(max_runs or OTHER_RUNS, OTHER_RUNS))
        if got.formable and (best is None or got.depth < best.depth):
            best = got
    return best or first
