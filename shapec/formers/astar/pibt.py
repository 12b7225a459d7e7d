"""PIBT: priority inheritance with backtracking (Okumura et al., AIJ 2022) for labelled robots.

One step of PIBT moves every robot at once (``kernels.pibt_step``, compiled): robots in
priority order each take the free candidate cell (its neighbours and its own cell) nearest its
own goal on true distances (BFS), ties broken by a seeded random number; a robot that takes
the cell of a robot not yet planned lends it its priority, and the latter must move away or
the former tries its next candidate (backtracking). With the swap operation of PIBT+/LaCAM3 a
robot that must pass another in a corridor steps back and pulls it along, so two robots can
trade places where one has settled on its goal. No vertex conflicts, no swaps of cells.
Priorities grow by one each step a robot is away from its goal and drop to their fraction on
arrival; ``lacam`` wraps this step into a complete search.

``Generator.step`` is that one step, with optional constraints (robots whose next cell is
fixed: LaCAM's low-level search); ``plan`` runs PIBT alone to the goals or a step cap.
"""

from __future__ import annotations

import mmap
import time
from collections.abc import Callable

import numpy as np

from shapec.formers.astar import kernels
from shapec.formers.astar.distances import agent_distances
from shapec.formers.astar.problem import (
    GridProblem,
    PlanningStopped,
    PlanResult,
    Status,
    diagnose,
    neighbour_table,
)
from shapec.trace import Event

#: No robot / no cell.
NONE = kernels.NO
#: Seconds between two progress reports.
PROGRESS_EVERY_S = 0.25
#: Seconds a planner keeps before its deadline per agent-step of its plan, to turn it into
#: (x, y) paths: 0.36 s wall for 10,000 agents x 478 steps (7.5e-8 a cell) on the loaded
#: machine (``benchmarks/astar_scale.py --big uniform,10000,256``); 2.7 x that is kept.
FINISH_S_PER_CELL = 2e-7
#: Arrays of at least this size that the step reads at random (``Generator.grad``) are put in
#: 2 MB pages (``huge_empty``).
HUGE_MIN_BYTES = 1 << 20
HUGE_PAGE = 2 << 20


class Generator:
    """PIBT's one-step configuration generator for one problem (labelled goals)."""

    def __init__(
        self, problem: GridProblem, dist: np.ndarray, seed: int, swap: bool = True
    ) -> None:
        n = problem.n
        cells = problem.grid.width * problem.grid.height
        self.n = n
        self.goal = np.array([problem.index(c) for c in problem.goals], dtype=np.int32)
        self.nbr = neighbour_table(problem).astype(np.int32)
        self.deg = (self.nbr >= 0).sum(axis=1).astype(np.int32)
        self.room = room_of(self.nbr, self.deg)
        self.dist = dist
        # the step reads an agent's candidate order from one byte a cell (``kernels``)
        self.grad = huge_empty((n, cells), np.uint8)
        kernels.gradient_rows(dist, self.nbr, 0, n, self.grad)
        self._nbr5 = np.concatenate([self.nbr, np.arange(cells, dtype=np.int32)[:, None]], axis=1)
        self.swap = swap
        self.owner = np.full(cells, NONE, dtype=np.int32)  # whose goal each cell is
        self.owner[self.goal] = np.arange(n, dtype=np.int32)
        self._now = np.full(cells, NONE, dtype=np.int32)
        self._next = np.full(cells, NONE, dtype=np.int32)
        self._frames = np.empty((n + 1, 4), dtype=np.int64)  # PIBT's unrolled recursion
        # xorshift64 must not start at 0; splitmix-style spreading keeps small seeds apart.
        self.state = np.array([(seed * 0x9E3779B97F4A7C15 + 1) % 2**64 or 1], dtype=np.uint64)

    def step(self, q_from: np.ndarray, order: np.ndarray, q_to: np.ndarray) -> bool:
        """Fill ``q_to`` (NONE where free, a cell where constrained); False when impossible."""
        return bool(kernels.pibt_step(
            q_from, q_to, order, self.grad, self._nbr5, self.deg, self.room,
            self.goal, self._now, self._next, kernels.ORDERS, self.state, self.swap,
            self._frames,
        ))  # fmt: skip

    def arrays(self) -> tuple:
        """The map and work arrays of ``kernels.pibt_step`` after the distance rows (for
        compiled callers: ``space.Space.visit``)."""
        return (self.grad, self._nbr5, self.deg, self.room, self._now, self._next,
                kernels.ORDERS, self.state, self.swap, self._frames)  # fmt: skip

    def next(self, q_from: np.ndarray, order: np.ndarray) -> np.ndarray:
        """The unconstrained next configuration (PIBT always finds one)."""
        q_to = np.full(self.n, NONE, dtype=np.int32)
        if not self.step(q_from, order, q_to):
            raise RuntimeError("PIBT found no configuration without constraints")  # a bug
        return q_to

    def cost_to_go(self, q: np.ndarray) -> int:
        return int(kernels.heuristic(q, self.dist))

    def at_goal(self, q: np.ndarray) -> int:
        return int(kernels.on_goal(q, self.goal))


def huge_empty(shape: tuple[int, ...], dtype: type) -> np.ndarray:
    """An uninitialised array in 2 MB pages where the system gives them (Linux's transparent
    huge pages, asked for with madvise), else ``np.empty``.

    The step reads one byte of ``grad`` per agent, each in its own row (4 KB apart on a
    64 x 64 map): in 4 KB pages that is a page-table walk per agent (numpy asks for huge
    pages itself only from 4 MiB, and 1,000 rows of 4,096 cells are 4,096,000 bytes). 44 us
    a LaCAM visit instead of 59 on the 1,000-agent uniform row, the same nodes
    (docs/astar.md, "Node rate").
    """
    nbytes = int(np.prod(shape)) * np.dtype(dtype).itemsize
    if nbytes < HUGE_MIN_BYTES or not hasattr(mmap, "MADV_HUGEPAGE"):
        return np.empty(shape, dtype)
    buf = mmap.mmap(-1, nbytes + HUGE_PAGE)  # anonymous, page-aligned: align to 2 MB in it
    raw = np.frombuffer(buf, np.uint8)
    off = -raw.ctypes.data % HUGE_PAGE
    buf.madvise(mmap.MADV_HUGEPAGE, off, nbytes + (-nbytes % mmap.PAGESIZE))
    return raw[off : off + nbytes].view(dtype).reshape(shape)


def room_of(nbr: np.ndarray, deg: np.ndarray) -> np.ndarray:
    """Per cell, a lower bound on its exits besides the cell an agent comes from, not counting
    dead ends: two or more is room to pass, which the swap checks of ``kernels`` read at once
    instead of looking at the neighbours (the swap checks were 90 of a step's 210 us)."""
    dead = np.where(nbr >= 0, deg[np.maximum(nbr, 0)] == 1, False).sum(axis=1)
    return (deg - 1 - dead).astype(np.int32)


def initial_priorities(gen: Generator, q: np.ndarray, by_depth: bool = True) -> np.ndarray:
    """PIBT's start priorities in [0, 1): the deeper an agent's goal lies inside a cluster of
    goals (``kernels.goal_depth``), the higher; among equal depths, the farther from it.

    An agent bound for the inside of a dense goal block then wins the conflicts against
    agents bound for its rim: on the seven 1,000-agent dense-block instances of
    ``benchmarks/astar_scale.py`` the final sum of costs went from 6.6-37.7 x the bound to
    5.6-11.9 x (docs/astar.md); on uniform goals, where goals rarely touch, the first plans
    stayed at 1.68-1.74 x. ``by_depth=False``: by distance alone (robots whose goals swap,
    ``scalable``: there the depth order made 10,000 robots' plan 1.6 x costlier).
    """
    d = gen.dist[np.arange(gen.n), q].astype(np.float64)
    if not d.size or not by_depth:
        return d / (d.max() + 1.0) if d.size else d
    depth = kernels.goal_depth(gen.nbr, gen.goal)[gen.goal].astype(np.float64)
    # depth is -1 everywhere when no free cell lies off the goals (every cell a goal)
    return (np.maximum(depth, 0.0) + d / (d.max() + 1.0)) / (max(depth.max(), 0.0) + 1.0)


def next_priorities(gen: Generator, prio: np.ndarray, q: np.ndarray) -> np.ndarray:
    """Plus one away from the goal, back to the fraction on it."""
    return kernels.next_priorities(prio, q, gen.goal)


def order_of(prio: np.ndarray) -> np.ndarray:
    return np.argsort(-prio, kind="stable").astype(np.int32)


def start(
    problem: GridProblem,
    planner: str,
    t0: float,
    deadline: float | None,
    rng: np.random.Generator,
    dist: np.ndarray | None = None,
    progress: Callable[[dict], None] | None = None,
) -> tuple[Generator, np.ndarray] | PlanResult:
    """A configuration generator for ``problem`` and its distance table (``dist`` when the
    caller has it, row i agent i's), or the result that ends the planner at once (an
    infeasible problem, a table too large, or the deadline passed while it was computed).
    ``progress``: the distance table's (``distances.agent_distances``)."""
    bad = diagnose(problem)
    if bad is not None:
        return PlanResult(bad[0], planner, None, 0.0, message=bad[1])
    try:
        if dist is None:
            dist = agent_distances(problem, deadline, progress)
    except PlanningStopped as stop:
        return PlanResult(stop.status, planner, None, time.perf_counter() - t0,
                          message=stop.message)  # fmt: skip
    return Generator(problem, dist, int(rng.integers(2**63))), dist


def warm_up() -> tuple[Generator, np.ndarray]:
    """Run PIBT's compiled kernels once on a tiny problem (its generator and distances).

    numba compiles a kernel on its first call and caches the machine code beside the module:
    this runs when the module is imported, before any planning clock starts, so no timed
    phase compiles (the first import after an install takes seconds, later ones a fraction).
    """
    from shapec.maps import GridMap

    p = GridProblem(GridMap.empty(3, 2), ((0, 0), (2, 0)), ((2, 0), (0, 0)), labelled=True)
    dist = agent_distances(p)
    gen = Generator(p, dist, 1)
    q = np.array([0, 2], dtype=np.int32)
    prio = initial_priorities(gen, q)
    q_to = gen.next(q, order_of(prio))
    next_priorities(gen, prio, q_to)
    gen.cost_to_go(q_to), gen.at_goal(q_to), kernels.edge_cost(q, q_to, gen.goal)
    occ = np.full(dist.shape[1], NONE, dtype=np.int32)
    kernels.target_swaps(q_to, order_of(prio), dist.copy(), gen.grad.copy(), gen.nbr,
                         gen.goal.copy(), gen.owner.copy(), occ)  # fmt: skip
    kernels.permute_rows(dist.copy(), np.array([1, 0], dtype=np.int32))
    kernels.greedy_assignment(dist[:, [0, 2]].T.copy())
    return gen, dist


def plan(
    problem: GridProblem,
    *,
    deadline: float | None = None,
    rng: np.random.Generator | None = None,
    max_steps: int | None = None,
    progress: Callable[[dict], None] | None = None,
) -> PlanResult:
    """PIBT alone until every robot stands on its own goal (labelled problems)."""
    t0 = time.perf_counter()
    rng = rng if rng is not None else np.random.default_rng(0)
    started = start(problem, "pibt", t0, deadline, rng, progress=progress)
    if isinstance(started, PlanResult):
        return started
    gen, dist = started
    q = np.array([problem.index(c) for c in problem.starts], dtype=np.int32)
    cap = max_steps if max_steps is not None else 20 * (problem.grid.width + problem.grid.height)
    prio = initial_priorities(gen, q)
    configs = [q]
    last = t0
    status, message = Status.SOLVED, ""
    while not np.array_equal(q, gen.goal):
        now = time.perf_counter()
        # the plan is converted to paths after the loop: keep time for that (a step's worth)
        if deadline is not None and now > deadline - FINISH_S_PER_CELL * q.size * len(configs):
            status, message = Status.TIMEOUT, "the planning deadline passed"
            break
        if len(configs) > cap:
            status, message = Status.FAILED, f"PIBT did not reach the goals in {cap} steps"
            break
        if progress is not None and now - last > PROGRESS_EVERY_S:
            last = now
            progress({"phase": "pibt", "steps": len(configs) - 1, "at_goal": gen.at_goal(q),
                      "elapsed_s": now - t0})  # fmt: skip
        q = gen.next(q, order_of(prio))
        configs.append(q)
        prio = next_priorities(gen, prio, q)
    elapsed = time.perf_counter() - t0
    paths = None
    if status is Status.SOLVED:
        paths = kernels.xy_paths(np.array(configs, dtype=np.int32), problem.grid.width)
    steps = len(configs) - 1
    if paths is None:
        message += f" ({gen.at_goal(q):,} of {problem.n:,} agents on their goals, step {steps})"
    events = [
        Event(0, "search_started", f"PIBT: {problem.n} labelled robots"),
        Event(steps if paths is not None else 0, "finished" if paths is not None else "failed",
              f"{status}: {steps} steps" + (f" ({message})" if message else ""),
              level="INFO" if paths is not None else "WARN"),
    ]  # fmt: skip
    return PlanResult(status, "pibt", paths, elapsed, None, message=message or "pibt",
                      events=events, distances=dist)  # fmt: skip


warm_up()
