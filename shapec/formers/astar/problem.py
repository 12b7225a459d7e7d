"""The grid formation problem: a map, interchangeable robots' start cells, the goal cluster.

Shared by both planners (``joint``, ``scalable``): the result type with its status enum, the
feasibility diagnosis done before any search, true grid distances (BFS from each goal cell),
the two lower bounds (assignment for sum of costs, bottleneck assignment for makespan), goal
placement (organism lattice, y up -> map cells, y = row from the top; see ``shapec.maps``) and
the start layouts (the thesis' lines, seeded random cells).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field
from enum import StrEnum

import numpy as np
from scipy import ndimage, sparse
from scipy.optimize import linear_sum_assignment
from scipy.sparse.csgraph import maximum_bipartite_matching, shortest_path

from shapec.formers.grid import (
    MAX_ARENA_SIDE,
    default_arena,
    line_starts,
    place_goal,
    random_starts,
)
from shapec.lattice import Cell, flip_row
from shapec.maps import GridMap
from shapec.trace import Event, GridTrace

#: Cost of one unit move, as in the thesis.
STEP_COST = 0.2
#: Distance value of a cell that a goal cannot reach.
UNREACHABLE = np.iinfo(np.int32).max // 4


class Status(StrEnum):
    """How a planner ended. EXACT: provably optimal plan; SOLVED: a valid plan."""

    EXACT = "EXACT"
    SOLVED = "SOLVED"
    TIMEOUT = "TIMEOUT"
    INFEASIBLE = "INFEASIBLE"
    INVALID_START = "INVALID_START"
    FAILED = "FAILED"

    @property
    def solved(self) -> bool:
        return self in (Status.EXACT, Status.SOLVED)


@dataclass(frozen=True, eq=False)
class GridProblem:
    """Robots on ``starts`` must end on exactly the cells ``goals``.

    Anonymous (the default, organisms): robots are interchangeable, any robot may take any
    goal cell. ``labelled``: robot i must end on ``goals[i]`` (MovingAI's MAPF).
    """

    grid: GridMap
    starts: tuple[Cell, ...]
    goals: tuple[Cell, ...]
    labelled: bool = False

    @property
    def n(self) -> int:
        return len(self.starts)

    def index(self, cell: Cell) -> int:
        """Flat cell index ``y * width + x``."""
        return cell[1] * self.grid.width + cell[0]

    def cell(self, index: int) -> Cell:
        y, x = divmod(int(index), self.grid.width)
        return x, y


@dataclass
class PlanResult:
    """What a planner returns: a status, the plan (if any) and its search statistics.

    ``paths[t, i]`` is robot i's (x, y) cell at step t, robot i starting on ``starts[i]``.
    ``sequential`` plans (the thesis' joint A*) move exactly one robot per step.
    """

    status: Status
    planner: str
    paths: np.ndarray | None
    plan_time_s: float
    heuristic: str | None = None
    expansions: int = 0
    generated: int = 0
    message: str = ""
    sequential: bool = False
    events: list[Event] = field(default_factory=list)
    series: dict[str, tuple[np.ndarray, np.ndarray]] = field(default_factory=dict)
    #: The planner's ``goal_distances`` table when it built one (the bounds reuse it).
    distances: np.ndarray | None = field(default=None, repr=False)
    #: The bottleneck assignment's makespan bound when the planner computed it (the same).
    makespan_bound: int | None = None
    #: Anytime planners (LaCAM*): when the first plan was found and its sum of costs.
    first_solution_s: float | None = None
    first_sum_of_costs: int | None = None

    def trace(self, problem: GridProblem) -> GridTrace:
        """The run trace for the recorder (start cells only when there is no plan).

        The recorder draws cells in the organism's y-up frame, so rows are flipped here
        (y_up = height - 1 - row): the map's first line ends up on top, the organism upright.
        """
        paths = self.paths
        if paths is None:
            paths = np.asarray(problem.starts, dtype=np.int64).reshape(1, problem.n, 2)
        height = problem.grid.height
        paths = paths.copy()
        paths[..., 1] = flip_row(paths[..., 1], height)
        obstacles = problem.grid.obstacle_cells()
        obstacles[:, 1] = flip_row(obstacles[:, 1], height)
        return GridTrace(
            paths=paths,
            width=problem.grid.width,
            height=problem.grid.height,
            obstacles=obstacles,
            goal_cells=[(x, flip_row(y, height)) for x, y in problem.goals],
            events=list(self.events),
            search_series=dict(self.series),
        )


def diagnose(problem: GridProblem) -> tuple[Status, str] | None:
    """Why the problem cannot be solved (status, message), or None when it may be.

    Checks cells on the map and free, distinct cells, equal counts, and that every free-space
    component holds as many robots as goal cells (robots cannot leave their component).
    """
    grid = problem.grid
    for what, cells, status in (
        ("start", problem.starts, Status.INVALID_START),
        ("goal", problem.goals, Status.INFEASIBLE),
    ):
        for c in cells:
            if not grid.inside(c):
                return status, f"{what} cell {c} is off the {grid.width}x{grid.height} map"
            if not grid.free(c):
                return status, f"{what} cell {c} is on an obstacle"
        if len(set(cells)) != len(cells):
            dup = next(c for c in cells if cells.count(c) > 1)
            return status, f"two {what} cells coincide at {dup}"
    if len(problem.starts) < len(problem.goals):
        return Status.INFEASIBLE, (
            f"too few robots: {len(problem.starts)} for {len(problem.goals)} goal cells"
        )
    if len(problem.starts) > len(problem.goals):
        return Status.INFEASIBLE, (
            f"{len(problem.starts)} robots for {len(problem.goals)} goal cells: every robot "
            "must take a goal cell (give as many robots as the organism has modules)"
        )
    labels, _ = ndimage.label(~grid.blocked)
    if problem.labelled:
        for i, (s, g) in enumerate(zip(problem.starts, problem.goals, strict=True)):
            if labels[s[1], s[0]] != labels[g[1], g[0]]:
                return Status.INFEASIBLE, (
                    f"goal unreachable: agent {i}'s goal {g} is not connected to its start {s}"
                )
        return None
    s_lab = np.bincount([labels[y, x] for x, y in problem.starts], minlength=labels.max() + 1)
    g_lab = np.bincount([labels[y, x] for x, y in problem.goals], minlength=labels.max() + 1)
    bad = np.nonzero(s_lab != g_lab)[0]
    if bad.size:
        k = int(bad[0])
        return Status.INFEASIBLE, (
            f"goal region unreachable: a connected part of the free space holds {s_lab[k]} "
            f"robots but {g_lab[k]} goal cells"
        )
    return None


def adjacency(grid: GridMap) -> sparse.csr_matrix:
    """The 4-connected free-cell graph over flat indices (blocked cells have no edges)."""
    h, w = grid.height, grid.width
    free = ~grid.blocked
    idx = np.arange(h * w).reshape(h, w)
    rows, cols = [], []
    right = free[:, :-1] & free[:, 1:]
    rows.append(idx[:, :-1][right])
    cols.append(idx[:, 1:][right])
    down = free[:-1, :] & free[1:, :]
    rows.append(idx[:-1, :][down])
    cols.append(idx[1:, :][down])
    r = np.concatenate(rows)
    c = np.concatenate(cols)
    data = np.ones(2 * r.size, dtype=np.int8)
    return sparse.csr_matrix((data, (np.r_[r, c], np.r_[c, r])), shape=(h * w, h * w))


def neighbour_table(problem: GridProblem) -> np.ndarray:
    """(cells, 4) flat indices of the free 4-neighbours, -1 where none."""
    grid, w, h = problem.grid, problem.grid.width, problem.grid.height
    idx = np.arange(w * h).reshape(h, w)
    free = ~grid.blocked
    out = np.full((h, w, 4), -1, dtype=np.int64)
    out[1:, :, 0] = np.where(free[:-1, :], idx[:-1, :], -1)  # up (row - 1)
    out[:, :-1, 1] = np.where(free[:, 1:], idx[:, 1:], -1)  # right
    out[:-1, :, 2] = np.where(free[1:, :], idx[1:, :], -1)  # down
    out[:, 1:, 3] = np.where(free[:, :-1], idx[:, :-1], -1)  # left
    out[~free] = -1
    return out.reshape(w * h, 4)


class PlanningStopped(Exception):
    """A planner's precomputation stopped: the deadline passed, or a table would not fit."""

    def __init__(self, status: Status, message: str) -> None:
        super().__init__(message)
        self.status = status
        self.message = message


#: Seconds between two progress reports of the bottleneck's bisection.
BOTTLENECK_PROGRESS_S = 0.25
#: Largest distance table (goals x cells, 4 bytes an entry) the planners build: 1 GB.
MAX_DISTANCE_ENTRIES = 250_000_000
#: BFS sources per batch between two looks at the clock.
BFS_BATCH = 8


def goal_distances(problem: GridProblem, deadline: float | None = None) -> np.ndarray:
    """True grid distance from each goal cell to every cell: shape (goals, width * height).

    Raises PlanningStopped (TIMEOUT) when ``deadline`` (a ``time.perf_counter()`` value)
    passes between two batches of BFS, or (FAILED) when the table would exceed
    ``MAX_DISTANCE_ENTRIES``.
    """
    goals = [problem.index(g) for g in problem.goals]
    ncells = problem.grid.width * problem.grid.height
    if len(goals) * ncells > MAX_DISTANCE_ENTRIES:
        raise PlanningStopped(Status.FAILED, (
            f"the distance table ({len(goals):,} goal cells x {ncells:,} map cells) would "
            f"exceed {MAX_DISTANCE_ENTRIES * 4 // 10**9} GB: give a smaller map (--map) or "
            f"fewer robots (at most {MAX_DISTANCE_ENTRIES // ncells:,} on this map)"
        ))  # fmt: skip
    adj = adjacency(problem.grid)
    # Left unwritten here and filled batch by batch: writing a table of hundreds of MB at
    # once (gear: 1,148 rows) costs a quarter of a second of page faults before the first
    # look at the clock.
    out = np.empty((len(goals), ncells), dtype=np.int32)
    for lo in range(0, len(goals), BFS_BATCH):
        if deadline is not None and time.perf_counter() > deadline:
            raise PlanningStopped(Status.TIMEOUT, "the planning deadline passed (distances)")
        rows = goals[lo : lo + BFS_BATCH]
        d = np.atleast_2d(shortest_path(adj, unweighted=True, directed=False, indices=rows))
        finite = np.isfinite(d)
        block = out[lo : lo + len(rows)]
        block[:] = UNREACHABLE
        block[finite] = d[finite].astype(np.int32)
    return out


def cost_matrix(problem: GridProblem, dist: np.ndarray) -> np.ndarray:
    """``C[i, j]`` = distance from robot i's start to goal j."""
    starts = np.array([problem.index(s) for s in problem.starts], dtype=np.int64)
    return dist[:, starts].T.copy()


def assignment(cost: np.ndarray) -> tuple[int, np.ndarray]:
    """Minimum-sum assignment of robots to goals: (total, goal of each robot)."""
    rows, cols = linear_sum_assignment(cost)
    goal_of = np.empty(cost.shape[0], dtype=np.int64)
    goal_of[rows] = cols
    return int(cost[rows, cols].sum()), goal_of


def bottleneck(
    cost: np.ndarray, deadline: float | None = None,
    progress: Callable[[dict], None] | None = None,
) -> int:  # fmt: skip
    """The smallest B such that every robot can take a distinct goal at distance <= B.

    A bisection over the distinct distances, one bipartite matching each (about a second
    each at 3,000 robots): ``deadline`` (a ``time.perf_counter()`` value) is looked at and
    ``progress`` (phase "bottleneck", B's bracket so far) called between two matchings;
    PlanningStopped (TIMEOUT) when the deadline passed, saying how far it got.
    """
    n = cost.shape[0]
    values = np.unique(cost[cost < UNREACHABLE])
    lo, hi = 0, values.size - 1
    last = time.perf_counter()
    rounds = 0
    while lo < hi:
        now = time.perf_counter()
        bracket = f"B in [{values[lo]}, {values[hi]}] after {rounds} matchings"
        if deadline is not None and now > deadline:
            raise PlanningStopped(Status.TIMEOUT, "the planning deadline passed (bottleneck "
                                  f"assignment of {n:,} robots: {bracket})")  # fmt: skip
        if progress is not None and now - last > BOTTLENECK_PROGRESS_S:
            last = now
            progress({"phase": "bottleneck", "message": bracket})
        rounds += 1
        mid = (lo + hi) // 2
        ok = sparse.csr_matrix(cost <= values[mid])
        match = maximum_bipartite_matching(ok, perm_type="column")
        if int((match >= 0).sum()) == n:
            hi = mid
        else:
            lo = mid + 1
    return int(values[lo]) if values.size else 0


def bottleneck_assignment(
    cost: np.ndarray, deadline: float | None = None,
    progress: Callable[[dict], None] | None = None,
) -> tuple[int, int, np.ndarray]:  # fmt: skip
    """Min-sum assignment among those with the least possible maximum distance.

    Returns (bottleneck B, total distance, goal of each robot): the makespan lower bound is
    met by the assignment, and its sum is the least any such assignment can have.
    ``deadline``, ``progress``: the bottleneck's (``bottleneck``; the min-sum assignment after
    it is one call, which the caller sizes against the time left).
    """
    b = bottleneck(cost, deadline, progress)
    cost = cost.astype(np.int64)
    # Any pair beyond B costs more than every allowed assignment together (int64: no overflow).
    capped = np.where(cost <= b, cost, int(cost[cost <= b].sum()) + 1)
    _, goal_of = assignment(capped)
    return b, int(cost[np.arange(cost.shape[0]), goal_of].sum()), goal_of


@dataclass(frozen=True)
class Bounds:
    """Lower bounds: sum of costs (min-sum assignment), makespan (bottleneck assignment)."""

    soc: int
    makespan: int


def lower_bounds(cost: np.ndarray) -> Bounds:
    soc, _ = assignment(cost)
    return Bounds(soc=soc, makespan=bottleneck(cost))

__all__ = ["MAX_ARENA_SIDE", "default_arena", "line_starts", "place_goal", "random_starts"]
