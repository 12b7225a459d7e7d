"""Formability: can a unit square still reach each module's docking pose when it is recruited?

The lattice model of docking (conventions in ``shapec.lattice``): a robot is a unit square that
drives straight along a lattice axis through free cells and turns in place only in a cell
whose four edge-neighbours hold no docked module. A search state is ``(cell, axis)``, axis 0
north-south and 1 east-west. A module docks by a last straight move along its parent side's
normal from its approach cell (the cell beyond it, away from the parent). It is reachable if
that approach state connects to open space (anything outside the organism's bounding box)
while the modules that may already be docked are obstacles:

* ``sequential`` (the thesis' token): exactly the modules recruited before it (lower ids);
* ``parallel`` (Liu and Winfield): every module recruits on all its sides at once, so any
  module outside its own subtree may already be docked (the conservative set).

Passing is a sufficient condition for the geometry of one robot among docked modules only;
other robots, timing and the controller are not modelled.

The free space away from the organism (cells at least two cells from every module) is kept as
runs per row, labelled once; only the band around the modules is searched cell by cell. The
sequential check sweeps recruitment order backwards and joins states with a union-find as
modules are freed; the parallel one searches from each approach state, remembering states
already shown open for a descendant.
"""

from __future__ import annotations

import bisect
from collections import deque
from collections.abc import Callable, Collection, Sequence
from dataclasses import dataclass
from typing import Literal

import numpy as np

from shapec.compiler.ir import Organism
from shapec.lattice import DIRECTIONS, Cell

Recruit = Literal["sequential", "parallel"]
RECRUIT_MODES: tuple[str, ...] = ("sequential", "parallel")
#: How many states a search that explains one problem may visit, and how many single-module
#: explanations it tries; problems after the first ``EXPLAINED`` get a short search (``BRIEF``
#: states) and list the modules it met.
EXPLAIN_STATES = 50_000
EXPLAIN_CANDIDATES = 8
EXPLAINED = 40
BRIEF_STATES = 300
_W = 1 << 32  # cell key = (y + _B) * _W + (x + _B): sorted keys run row by row
_B = 1 << 30


@dataclass(frozen=True)
class Problem:
    """A module whose docking pose cannot be reached once ``blockers`` are docked.

    ``occupied_by`` is the module already docked in the approach cell, if that is the reason.
    """

    module: int
    cell: Cell
    approach: Cell
    blockers: tuple[int, ...]
    occupied_by: int | None = None

    def message(self) -> str:
        where = f"module {self.module} at {self.cell}"
        return f"{where} cannot be reached once {_modules(self.blockers)} docked"

    def to_json(self) -> dict:
        return {
            "module": self.module,
            "cell": list(self.cell),
            "approach": list(self.approach),
            "blockers": list(self.blockers),
            "occupied_by": self.occupied_by,
        }


def _modules(ids: Sequence[int], shown: int = 4) -> str:
    names = [str(i) for i in ids[:shown]]
    if len(ids) > shown:
        names.append(f"{len(ids) - shown:,} more")
    if len(names) == 1:
        return f"module {names[0]} is"
    return f"modules {', '.join(names[:-1])} and {names[-1]} are"


@dataclass(frozen=True)
class Formability:
    """The result of a check: the problems, in recruitment order (empty: formable)."""

    recruit: str
    problems: tuple[Problem, ...]

    @property
    def formable(self) -> bool:
        return not self.problems

    def to_json(self) -> dict:
        return {"formable": self.formable, "problems": [p.to_json() for p in self.problems]}


def axis(direction: int) -> int:
    """The lattice axis of a direction: 0 north-south, 1 east-west."""
    return direction % 2


class _DSU:
    def __init__(self, n: int) -> None:
        self.parent = list(range(n))

    def find(self, a: int) -> int:
        parent = self.parent
        while parent[a] != a:
            parent[a] = parent[parent[a]]
            a = parent[a]
        return a

    def union(self, a: int, b: int) -> int:
        """Join the sets; the root that stopped being one (-1: already joined)."""
        ra, rb = self.find(a), self.find(b)
        if ra == rb:
            return -1
        self.parent[max(ra, rb)] = min(ra, rb)
        return max(ra, rb)

    def copy(self) -> _DSU:
        out = _DSU(0)
        out.parent = list(self.parent)
        return out


class Space:
    """The lattice around a set of cells (the organism's, by module id) as a search graph.

    Band cells (within one cell, diagonals included, of a listed cell) are searched one by
    one; the rest of the plane is free and every cell of it can turn, so it is kept as
    components of row runs: component 0 is open space, others are enclosed cavities.
    """

    OPEN = 0

    def __init__(self, cells: Sequence[Cell]) -> None:
        pts = np.asarray(cells, dtype=np.int64).reshape(-1, 2)
        offs = np.array([(dx, dy) for dy in (-1, 0, 1) for dx in (-1, 0, 1)], dtype=np.int64)
        band = (pts[:, None, :] + offs[None, :, :]).reshape(-1, 2)
        keys = np.unique((band[:, 1] + _B) * _W + (band[:, 0] + _B))
        self.n = len(keys)
        xs, ys = keys % _W - _B, keys // _W - _B
        self.xs, self.ys = xs.tolist(), ys.tolist()
        self.index: dict[Cell, int] = {
            c: i for i, c in enumerate(zip(self.xs, self.ys, strict=True))
        }
        mod = np.full(self.n, -1, dtype=np.int64)
        mkeys = (pts[:, 1] + _B) * _W + (pts[:, 0] + _B)
        mod[np.searchsorted(keys, mkeys)] = np.arange(len(pts))
        #: module id listed at each band cell, -1 for none
        self.module: list[int] = mod.tolist()
        runs = self._label_runs(keys, xs, ys)
        nb = np.full((self.n, 4), -1, dtype=np.int64)
        far = np.full((self.n, 4), -1, dtype=np.int64)
        for d, (dx, dy) in enumerate(DIRECTIONS):
            nkeys = keys + dy * _W + dx
            pos = np.minimum(np.searchsorted(keys, nkeys), self.n - 1)
            found = keys[pos] == nkeys
            nb[found, d] = pos[found]
            far[~found, d] = runs(nkeys[~found], xs[~found] + dx)
        #: band neighbour index of cell i in direction d at ``4 * i + d`` (-1: not in the band)
        self.nb: list[int] = nb.ravel().tolist()
        #: far component of that neighbour (-1: the neighbour is in the band)
        self.far: list[int] = far.ravel().tolist()
        self.arrays = (mod, nb, far)  # the same as arrays, for the vectorised set-up
        #: for each cavity, the (band cell, direction) pairs that step into it
        self.cavity_doors: list[list[tuple[int, int]]] = [[] for _ in range(self.components)]
        ii, dd = np.nonzero(far > self.OPEN)
        for i, d in zip(ii.tolist(), dd.tolist(), strict=True):
            self.cavity_doors[self.far[4 * i + d]].append((i, d))

    def _label_runs(
        self, keys: np.ndarray, xs: np.ndarray, ys: np.ndarray
    ) -> Callable[[np.ndarray, np.ndarray], np.ndarray]:
        """Label the far runs inside rows of the band; return a lookup key -> component."""
        same_row = ys[1:] == ys[:-1]
        gap = same_row & (xs[1:] - xs[:-1] > 1)
        starts, ends, rows = xs[:-1][gap] + 1, xs[1:][gap] - 1, ys[:-1][gap]
        nrun = len(starts)
        # Row extent of the band: a run of a neighbouring row beyond it is open space.
        row_ids, first = np.unique(ys, return_index=True)
        last = np.r_[first[1:], len(ys)] - 1
        lo = dict(zip(row_ids.tolist(), xs[first].tolist(), strict=True))
        hi = dict(zip(row_ids.tolist(), xs[last].tolist(), strict=True))
        by_row: dict[int, list[int]] = {}
        for r, y in enumerate(rows.tolist()):
            by_row.setdefault(y, []).append(r)
        s_l, e_l = starts.tolist(), ends.tolist()
        dsu = _DSU(nrun + 1)  # node nrun: open space
        for y, rs in by_row.items():
            for dy in (-1, 1):
                yy = y + dy
                if yy not in lo:
                    for r in rs:
                        dsu.union(r, nrun)
                    continue
                other = by_row.get(yy, [])
                ostarts = [s_l[o] for o in other]
                for r in rs:
                    a, b = s_l[r], e_l[r]
                    if a < lo[yy] or b > hi[yy]:
                        dsu.union(r, nrun)
                    k = max(bisect.bisect_right(ostarts, a) - 1, 0)
                    while k < len(other) and s_l[other[k]] <= b:
                        if e_l[other[k]] >= a:
                            dsu.union(r, other[k])
                        k += 1
        roots = [dsu.find(r) for r in range(nrun + 1)]
        label = {roots[nrun]: self.OPEN}
        comp = np.empty(nrun, dtype=np.int64)
        for r in range(nrun):
            comp[r] = label.setdefault(roots[r], len(label))
        self.components = len(label)
        run_keys = (rows + _B) * _W + (starts + _B)

        def lookup(nkeys: np.ndarray, nx: np.ndarray) -> np.ndarray:
            out = np.full(len(nkeys), self.OPEN, dtype=np.int64)
            if nrun:
                pos = np.searchsorted(run_keys, nkeys, side="right") - 1
                ok = pos >= 0
                p = np.where(ok, pos, 0)
                inside = ok & (rows[p] == (nkeys // _W - _B)) & (ends[p] >= nx)
                out[inside] = comp[p[inside]]
            return out

        return lookup

    # ------------------------------------------------------------------ searching
    def turnable(self, i: int, free: Callable[[int], bool]) -> bool:
        """Can a square turn in band cell ``i`` (it and its four edge-neighbours free)?"""
        return free(i) and all(j < 0 or free(j) for j in self.nb[4 * i : 4 * i + 4])

    def search(
        self,
        start: tuple[int, int],
        free: Callable[[int], bool],
        is_open: Callable[[int], bool] | None = None,
        cap: int | None = None,
    ) -> tuple[bool, list[int]]:
        """Breadth-first search from band state ``start`` = (cell index, axis).

        Returns (reached open space, visited states as ``2 * cell + axis``). ``is_open`` may
        declare a state already known to be connected to open space; ``cap`` bounds the
        visited states (hitting it counts as not reached).
        """
        s0 = 2 * start[0] + start[1]
        seen = {s0}
        order = [s0]
        queue = deque(order)
        cavities: set[int] = set()
        nb, far = self.nb, self.far
        while queue:
            s = queue.popleft()
            if is_open is not None and is_open(s):
                return True, order
            i, ax = divmod(s, 2)
            nxt: list[int] = []
            for d in (ax, ax + 2):
                j = nb[4 * i + d]
                if j >= 0:
                    if free(j):
                        nxt.append(2 * j + ax)
                    continue
                comp = far[4 * i + d]
                if comp == self.OPEN:
                    return True, order
                if comp not in cavities:
                    cavities.add(comp)
                    for k, e in self.cavity_doors[comp]:
                        if free(k):
                            nxt.append(2 * k + axis(e))
            if self.turnable(i, free):
                nxt.append(s ^ 1)
            for t in nxt:
                if t not in seen:
                    seen.add(t)
                    order.append(t)
                    queue.append(t)
            if cap is not None and len(order) > cap:
                return False, order
        return False, order


def static_union(sp: Space) -> tuple[_DSU, bytearray]:
    """The union-find over a space's states (band states, then far components) with every
    listed cell docked, and which band states it joins with open space: those stay open
    whatever is docked. (Built at once as connected components of the state graph: each
    state's parent is its component's smallest state, the root the union-find would keep.)"""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    mod, nb, far = sp.arrays
    n = sp.n
    free = mod < 0
    nbc = np.maximum(nb, 0)
    module_nb = (nb >= 0) & (mod[nbc] >= 0)
    rows: list[np.ndarray] = []
    cols: list[np.ndarray] = []
    for d in range(4):
        if d < 2:  # a band neighbour along the axis, each pair once
            i = np.nonzero(free & (nb[:, d] >= 0) & ~module_nb[:, d])[0]
            rows.append(2 * i + d)
            cols.append(2 * nb[i, d] + d)
        i = np.nonzero(free & (nb[:, d] < 0))[0]  # a far component
        rows.append(2 * i + (d & 1))
        cols.append(2 * n + far[i, d])
    i = np.nonzero(free & ~module_nb.any(axis=1))[0]  # a square can turn here
    rows.append(2 * i)
    cols.append(2 * i + 1)
    size = 2 * n + sp.components
    r, c = np.concatenate(rows), np.concatenate(cols)
    graph = coo_matrix((np.ones(len(r), dtype=np.int8), (r, c)), shape=(size, size))
    _, labels = connected_components(graph, directed=False)
    root = np.full(labels.max() + 1, size, dtype=np.int64)
    np.minimum.at(root, labels, np.arange(size))
    dsu = _DSU(0)
    dsu.parent = root[labels].tolist()
    opened = labels[: 2 * n] == labels[2 * n + Space.OPEN]
    return dsu, bytearray(opened.astype(np.uint8).tobytes())


class Sweep:
    """A union-find over a space's states with every listed cell docked, from which cells are
    freed one at a time (freeing only joins states, so it never undoes a join).

    ``goals[k]`` is the approach state ``(cell index, axis)`` of the module at ``cells[k]``
    (``of`` fills it for an organism). ``reachable(k)`` asks whether it is joined with open
    space now; ``reachable_if_freed(k)`` asks the same as if cell ``k`` were freed too,
    without freeing it.
    """

    def __init__(self, space: Space, static: _DSU, cells: Sequence[Cell]) -> None:
        sp = self.space = space
        self.dsu = static.copy()
        self.find = self.dsu.find
        self.base = 2 * sp.n
        #: band cell of each listed cell (module)
        self.at = [sp.index[c] for c in cells]
        self.docked = bytearray(sp.n)
        for i in self.at:
            self.docked[i] = 1
        # Docked cells among each cell and its four neighbours: 0 means a square can turn.
        _, nbs, _ = sp.arrays
        dock = np.frombuffer(bytes(self.docked), dtype=np.uint8).astype(np.int64)
        around = np.where(nbs >= 0, dock[np.maximum(nbs, 0)], 0).sum(axis=1)
        self.blocked: list[int] = (dock + around).tolist()
        self.goals: list[tuple[int, int]] = []

    @classmethod
    def of(cls, checker: Checker, org: Organism) -> Sweep:
        """The sweep of ``org``'s modules, its goals their approach states."""
        sweep = cls(checker.space, checker.dsu, org.cells())
        index = checker.space.index
        for m in org.modules:
            approach, out = _approach(org, m.id)
            sweep.goals.append((index[approach], out & 1))
        return sweep

    def _new_edges(self, i: int) -> list[tuple[int, int]]:
        """The state pairs joined when band cell ``i`` is freed."""
        sp, docked, blocked = self.space, self.docked, self.blocked
        nbi, fi = sp.nb[4 * i : 4 * i + 4], sp.far[4 * i : 4 * i + 4]
        edges = []
        for d in range(4):
            j, ax = nbi[d], d & 1
            if j < 0:
                edges.append((2 * i + ax, self.base + fi[d]))
            elif not docked[j]:
                edges.append((2 * i + ax, 2 * j + ax))
        for k in (i, *nbi):
            if k >= 0 and blocked[k] == 1 and (k == i or not docked[k]):
                edges.append((2 * k, 2 * k + 1))
        return edges

    def free(self, m: int) -> list[int]:
        """Free module ``m``'s cell (it must be docked); the roots that stopped being roots."""
        i = self.at[m]
        gone = [r for a, b in self._new_edges(i) if (r := self.dsu.union(a, b)) >= 0]
        self.docked[i] = 0
        for k in (i, *self.space.nb[4 * i : 4 * i + 4]):
            if k >= 0:
                self.blocked[k] -= 1
        return gone

    def roots_if_freed(self, m: int) -> list[int]:
        """The roots ``reachable_if_freed(m)`` looks at (it may change only if one of them is
        joined to another, or if a cell within two steps of ``m``'s is freed)."""
        j, ax = self.goals[m]
        out = [self.find(2 * j + ax), self.find(self.base + Space.OPEN)]
        for a, b in self._new_edges(self.at[m]):
            out += (self.find(a), self.find(b))
        return out

    def reachable(self, m: int) -> bool:
        j, ax = self.goals[m]
        return not self.docked[j] and self.find(2 * j + ax) == self.find(self.base + Space.OPEN)

    def reachable_if_freed(self, m: int) -> bool:
        return self.open_if_freed(self.at[m], self.goals[m])

    def open_if_freed(self, i: int, goal: tuple[int, int]) -> bool:
        """Would state ``goal`` be joined with open space if band cell ``i`` were freed?"""
        j, ax = goal
        if self.docked[j]:
            return False
        goal, open_ = self.find(2 * j + ax), self.find(self.base + Space.OPEN)
        if goal == open_:
            return True
        local: dict[int, int] = {}  # a small union-find over the roots the new edges touch

        def root(a: int) -> int:
            while local.get(a, a) != a:
                a = local[a]
            return a

        for a, b in self._new_edges(i):
            ra, rb = root(self.find(a)), root(self.find(b))
            if ra != rb:
                local[ra] = rb
        return root(goal) == root(open_)


class DrawingPeel:
    """The drawn cells of ``shapec import``, all docked at first, peeled one at a time
    (``dsl.bitmap.peel_tree``): may a cell be docked last, with the cells still drawn
    docked, if its parent is a given neighbour?"""

    def __init__(self, cells: Sequence[Cell]) -> None:
        cells = list(cells)
        self.space = Space(cells)
        dsu, _ = static_union(self.space)
        self.sweep = Sweep(self.space, dsu, cells)
        self.number = {c: k for k, c in enumerate(cells)}
        # Per row and column, the drawn cells in order and the span of those still docked
        # (indices into the order, moved inwards as cells go: amortised linear in all).
        lines: dict[tuple[int, int], list[int]] = {}
        for x, y in cells:
            lines.setdefault((0, y), []).append(x)
            lines.setdefault((1, x), []).append(y)
        self.lines = {key: sorted(v) for key, v in lines.items()}
        self.lo = dict.fromkeys(self.lines, 0)
        self.hi = {key: len(v) - 1 for key, v in self.lines.items()}

    def _goal(self, cell: Cell, parent: Cell) -> tuple[int, int]:
        dx, dy = cell[0] - parent[0], cell[1] - parent[1]
        return self.space.index[(cell[0] + dx, cell[1] + dy)], 0 if dx == 0 else 1

    def can_leave(self, cell: Cell, parent: Cell) -> bool:
        """Is the approach state of ``cell`` (docking to ``parent``) joined with open space
        once ``cell`` itself is free?"""
        k = self.number[cell]
        return self.sweep.open_if_freed(self.sweep.at[k], self._goal(cell, parent))

    def straight_out(self, cell: Cell, parent: Cell) -> bool:
        """Is the line from ``cell`` away from ``parent`` free out of the drawing's box?"""
        dx, dy = cell[0] - parent[0], cell[1] - parent[1]
        key, at, step = ((0, cell[1]), cell[0], dx) if dy == 0 else ((1, cell[0]), cell[1], dy)
        values = self.lines[key]
        index, docked = self.space.index, self.sweep.docked

        def is_docked(v: int) -> bool:
            c = (v, key[1]) if key[0] == 0 else (key[1], v)
            return bool(docked[index[c]])

        if step > 0:
            hi = self.hi[key]
            while hi >= 0 and not is_docked(values[hi]):
                hi -= 1
            self.hi[key] = hi
            return hi < 0 or values[hi] <= at
        lo = self.lo[key]
        while lo < len(values) and not is_docked(values[lo]):
            lo += 1
        self.lo[key] = lo
        return lo >= len(values) or values[lo] >= at

    def turns_at_approach(self, cell: Cell, parent: Cell) -> bool:
        """Can a square turn in the approach cell of ``cell`` (docking to ``parent``) with
        the cells still drawn docked, ``cell`` itself free: is no edge neighbour of it docked?
        Otherwise the docking run starts flush along docked cells, farther back."""
        dx, dy = cell[0] - parent[0], cell[1] - parent[1]
        ax, ay = cell[0] + dx, cell[1] + dy
        index, docked = self.space.index, self.sweep.docked
        for n in ((ax + 1, ay), (ax - 1, ay), (ax, ay + 1), (ax, ay - 1)):
            i = index.get(n)
            if n != cell and i is not None and docked[i]:
                return False
        return True

    def remove(self, cell: Cell) -> None:
        self.sweep.free(self.number[cell])


def _approach(org: Organism, m: int) -> tuple[Cell, int]:
    """The approach cell of module ``m`` and the direction of its last move's opposite."""
    mod = org.modules[m]
    out = (mod.heading + 2) % 4  # away from the parent
    dx, dy = DIRECTIONS[out]
    return (mod.cell[0] + dx, mod.cell[1] + dy), out


def preorder(org: Organism) -> tuple[list[int], list[int]]:
    """Token (depth-first) order: ``tin[m]`` and ``tout[m]`` so that subtree(m) is
    ``{k : tin[m] <= tin[k] < tout[m]}``."""
    n = len(org.modules)
    tin, tout = [0] * n, [0] * n
    t = 0
    stack: list[tuple[int, bool]] = [(0, True)]
    while stack:
        m, entering = stack.pop()
        if not entering:
            tout[m] = t
            continue
        tin[m] = t
        t += 1
        stack.append((m, False))
        stack.extend((c, True) for c in reversed(org.children[m]))
    return tin, tout


class Checker:
    """Formability of one organism's layout (reuse it to check several sibling orders of it:
    the cells stay, only the ids move)."""

    def __init__(self, org: Organism) -> None:
        self.org = org
        self.space = Space(org.cells())
        self.dsu, self.static_open = static_union(self.space)

    # ------------------------------------------------------------------ sequential
    def _sequential(self, org: Organism) -> list[int]:
        """Modules unreachable in recruitment order (ids), by a backward sweep: free the
        modules from the last recruited down, joining states as they open up."""
        sweep = Sweep.of(self, org)
        bad: list[int] = []
        for m in range(len(org.modules) - 1, 0, -1):
            sweep.free(m)
            if not sweep.reachable(m):
                bad.append(m)
        bad.reverse()
        return bad

    # ------------------------------------------------------------------ explaining
    def ident(self, org: Organism) -> list[int]:
        """The module id of ``org`` at each band cell (-1 for none)."""
        ident = [-1] * self.space.n
        for k, c in enumerate(org.cells()):
            ident[self.space.index[c]] = k
        return ident

    def explain(
        self,
        org: Organism,
        m: int,
        free: Callable[[int], bool],
        ident: list[int],
        brief: bool = False,
    ) -> Problem:
        """Which docked modules keep module ``m`` out: the one in its approach cell, the
        single modules whose absence would let it in, or else all that block a move
        (``brief``: those met in a short search)."""
        sp = self.space
        approach, out = _approach(org, m)
        cell = org.modules[m].cell
        a = sp.index[approach]
        if not free(a):
            return Problem(m, cell, approach, (ident[a],), ident[a])
        is_open = self.static_open.__getitem__
        cap = BRIEF_STATES if brief else EXPLAIN_STATES
        _, seen = sp.search((a, axis(out)), free, is_open, cap)
        parent = org.modules[m].parent
        walls: set[int] = set()  # docked next to a visited cell: each blocks a move or a turn
        for s in seen:
            for j in sp.nb[4 * (s // 2) : 4 * (s // 2) + 4]:
                if j >= 0 and not free(j) and ident[j] != parent:
                    walls.add(ident[j])
        # Rank: the most recently docked first, then try each alone.
        candidates = sorted(walls, reverse=True)
        single = []
        for b in candidates[: 0 if brief else EXPLAIN_CANDIDATES]:
            bi = sp.index[org.modules[b].cell]

            def without(j: int, bi: int = bi) -> bool:
                return j == bi or free(j)

            if sp.search((a, axis(out)), without, is_open, EXPLAIN_STATES)[0]:
                single.append(b)
        blockers = tuple(sorted(single or candidates))
        return Problem(m, cell, approach, blockers)

    def reachable(self, org: Organism, m: int, docked: Collection[int]) -> bool:
        """Can module ``m`` of ``org`` (this layout) be reached with exactly ``docked`` (module
        ids) docked?"""
        sp = self.space
        cells = {sp.index[org.modules[k].cell] for k in docked}
        approach, out = _approach(org, m)
        a = sp.index[approach]
        if a in cells:
            return False
        free = lambda j: j not in cells  # noqa: E731
        return sp.search((a, axis(out)), free, self.static_open.__getitem__)[0]

    def check(
        self, org: Organism | None = None, recruit: str = "sequential", explained: int = EXPLAINED
    ) -> Formability:
        """Check ``org`` (this layout, possibly another sibling order) for ``recruit``; the
        first ``explained`` problems get the full explanation. (Parallel recruitment:
        ``schedule.parallel_schedule``.)"""
        org, long = org or self.org, explained
        if recruit != "sequential":
            raise ValueError("Checker checks sequential recruitment; parallel: compiler.schedule")
        bad = self._sequential(org)
        ident = self.ident(org)
        problems = tuple(
            self.explain(org, m, lambda j, m=m: ident[j] < 0 or ident[j] >= m, ident, k >= long)
            for k, m in enumerate(bad)
        )
        return Formability(recruit, problems)


def approach_path(
    occupied: Collection[Cell], cell: Cell, direction: int
) -> list[tuple[Cell, int]] | None:
    """A lattice path for a unit square from open space to ``cell``, arriving by a straight
    move in world ``direction`` (0 = +y ... 3 = -x; the docking side's inward normal), with
    ``occupied`` cells as obstacles; None if there is none.

    The path is a list of ``(cell, axis)`` states, first one outside the bounding box of
    ``occupied`` plus ``cell``, last one ``(cell, axis(direction))``. A step changes either the
    cell along the axis (straight) or the axis in place (a turn, where all four
    edge-neighbours are free). The search runs backwards from the docking pose.
    """
    occ = set(occupied)
    if cell in occ:
        return None
    dx, dy = DIRECTIONS[direction]
    start = (cell[0] - dx, cell[1] - dy)  # the approach cell
    if start in occ:
        return None
    pts = [*occ, cell]
    x0, x1 = min(p[0] for p in pts) - 1, max(p[0] for p in pts) + 1
    y0, y1 = min(p[1] for p in pts) - 1, max(p[1] for p in pts) + 1
    goal = (cell, axis(direction))
    first = (start, axis(direction))
    back: dict[tuple[Cell, int], tuple[Cell, int] | None] = {goal: None, first: goal}
    queue = deque([first])

    def free(c: Cell) -> bool:
        return c not in occ

    while queue:
        state = queue.popleft()
        (x, y), ax = state
        if not (x0 < x < x1 and y0 < y < y1):
            path = [state]
            while (prev := back[path[-1]]) is not None:
                path.append(prev)
            return path
        moves = []
        for d in (ax, ax + 2):
            ddx, ddy = DIRECTIONS[d]
            nxt = (x + ddx, y + ddy)
            if free(nxt):
                moves.append((nxt, ax))
        if all(free((x + ddx, y + ddy)) for ddx, ddy in DIRECTIONS):
            moves.append(((x, y), 1 - ax))
        for s in moves:
            if s not in back:
                back[s] = state
                queue.append(s)
    return None
