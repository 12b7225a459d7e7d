"""PIBT: priority inheritance with backtracking (Okumura et al., AIJ 2022) for labelled robots.

One step of PIBT moves every robot at once: robots in priority order each take the free
candidate cell (its neighbours and its own cell) nearest its own goal on true distances
(BFS), ties broken by preferring a cell nobody else stands on, then one whose robot is not
on its own goal (ours: settled robots are pushed less), then by a seeded random number; a
robot that takes the cell of a robot not yet planned lends it its priority, and the latter
must move away or the former tries its next candidate (backtracking). No vertex conflicts, no
swaps. Priorities grow by one each step a robot is away from its goal and drop to their
fraction on arrival, so every robot reaches its goal eventually on graphs where PIBT is
complete (every cell on a cycle); ``lacam`` wraps this step into a complete search.

``Generator.step`` is that one step, with optional constraints (robots whose next cell is
fixed: LaCAM's low-level search); ``plan`` runs PIBT alone to the goals or a step cap.
"""

from __future__ import annotations

import sys
import time
from collections.abc import Callable, Sequence

import numpy as np

from shapec.formers.astar.problem import (
    GridProblem,
    PlanningStopped,
    PlanResult,
    Status,
    diagnose,
    goal_distances,
    neighbour_table,
)
from shapec.trace import Event

Config = tuple[int, ...]
#: No robot / no cell.
NONE = -1
#: Seconds between two progress reports.
PROGRESS_EVERY_S = 0.25


class Generator:
    """PIBT's one-step configuration generator for one problem (labelled goals)."""

    def __init__(self, problem: GridProblem, dist: np.ndarray, rng: np.random.Generator) -> None:
        n = problem.n
        ncells = problem.grid.width * problem.grid.height
        self.n = n
        self.goal = [problem.index(c) for c in problem.goals]
        table = neighbour_table(problem)
        self.cands = [[int(c)] + [int(u) for u in row if u >= 0] for c, row in enumerate(table)]
        self.dist = [dist[i].tolist() for i in range(n)]  # robot i's distance to its goal
        self.rng = rng
        self.now = [NONE] * ncells  # robot on each cell in the current configuration
        self.nxt = [NONE] * ncells  # robot reserving each cell in the next configuration
        self.q_from: Sequence[int] = ()
        self.q_to: list[int] = []
        self._tie: list[float] = []
        self._fixed: set[int] = set()
        self._broken = False
        sys.setrecursionlimit(max(sys.getrecursionlimit(), 4 * n + 1000))

    def step(
        self, q_from: Config, order: Sequence[int], fixed: Sequence[tuple[int, int]] = ()
    ) -> Config | None:
        """The next configuration, or None when the constraints ``fixed`` cannot be met."""
        n = self.n
        self.q_from = q_from
        self.q_to = q_to = [NONE] * n
        now, nxt = self.now, self.nxt
        for i, v in enumerate(q_from):
            now[v] = i
        ok = True
        try:
            for i, v in fixed:
                if nxt[v] != NONE:
                    ok = False
                    break
                j = now[v]
                if j != NONE and j != i and q_to[j] == q_from[i]:
                    ok = False  # a swap with an already fixed robot
                    break
                q_to[i] = v
                nxt[v] = i
            if ok:
                self._tie = self.rng.random(n * 5).tolist()
                self._fixed = {i for i, _ in fixed}
                self._broken = False
                for i in order:
                    if q_to[i] == NONE:
                        self._pibt(i)  # a robot that cannot move stays (checked below)
                ok = ok and not self._broken and _conflict_free(q_from, q_to, now)
            return tuple(q_to) if ok else None
        finally:
            for v in q_from:
                now[v] = NONE
            for v in q_to:
                if v != NONE:
                    nxt[v] = NONE

    def _pibt(self, i: int) -> bool:
        here = self.q_from[i]
        now, nxt, q_to, d = self.now, self.nxt, self.q_to, self.dist[i]
        tie = self._tie
        cands = self.cands[here]
        base = 5 * i
        goal = self.goal

        def crowd(u: int) -> int:  # 0 free (or our own cell), 1 taken, 2 someone's goal
            j = now[u]
            return 0 if j in (NONE, i) else 2 if goal[j] == u else 1

        keyed = sorted(
            range(len(cands)), key=lambda k: (d[cands[k]], crowd(cands[k]), tie[base + k])
        )
        for k in keyed:
            u = cands[k]
            if nxt[u] != NONE:
                continue
            j = now[u]
            if j != NONE and q_to[j] == here:
                continue  # j moves onto our cell: taking its cell would be a swap
            nxt[u] = i
            q_to[i] = u
            if j in (NONE, i):
                return True
            if q_to[j] == NONE and not self._pibt(j):
                continue  # j could not leave: try the next candidate (u stays reserved by j)
            return True
        q_to[i] = here
        holder = nxt[here]
        if holder != NONE and holder != i and holder in self._fixed:
            self._broken = True  # a constraint took our cell: no configuration from here
        nxt[here] = i  # staying; a robot that pushed us tries its next candidate
        return False


def _conflict_free(q_from: Sequence[int], q_to: Sequence[int], now: list[int]) -> bool:
    """No two robots on one cell, no two robots trading cells."""
    if len(set(q_to)) != len(q_to):
        return False
    for i, v in enumerate(q_to):
        j = now[v]
        if j != NONE and j != i and q_to[j] == q_from[i]:
            return False
    return True


def initial_priorities(gen: Generator, q: Config) -> list[float]:
    """PIBT's start priorities: distance to the goal scaled into [0, 1) (farther first)."""
    n = gen.n
    top = max(1, max(gen.dist[i][q[i]] for i in range(n)) + 1)
    return [gen.dist[i][q[i]] / top for i in range(n)]


def next_priorities(gen: Generator, prio: Sequence[float], q: Config) -> list[float]:
    """Plus one away from the goal, back to the fraction on it."""
    goal = gen.goal
    return [p + 1.0 if q[i] != goal[i] else p - int(p) for i, p in enumerate(prio)]


def order_of(prio: Sequence[float]) -> list[int]:
    return sorted(range(len(prio)), key=lambda i: -prio[i])


def to_paths(problem: GridProblem, configs: Sequence[Config]) -> np.ndarray:
    flat = np.array(configs, dtype=np.int64)
    w = problem.grid.width
    return np.stack([flat % w, flat // w], axis=2)


def labelled_distances(problem: GridProblem, deadline: float | None = None) -> np.ndarray:
    """Row i: true grid distance from robot i's own goal to every cell (or PlanningStopped)."""
    return goal_distances(problem, deadline)


def start(
    problem: GridProblem,
    planner: str,
    t0: float,
    deadline: float | None,
    rng: np.random.Generator,
) -> tuple[Generator, np.ndarray] | PlanResult:
    """A configuration generator for ``problem`` and its distance table, or the result that
    ends the planner at once (an infeasible problem, or the deadline passed while the distance
    tables were built)."""
    bad = diagnose(problem)
    if bad is not None:
        return PlanResult(bad[0], planner, None, 0.0, message=bad[1])
    try:
        dist = labelled_distances(problem, deadline)
        return Generator(problem, dist, rng), dist
    except PlanningStopped as stop:
        return PlanResult(stop.status, planner, None, time.perf_counter() - t0,
                          message=stop.message)  # fmt: skip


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
    started = start(problem, "pibt", t0, deadline, rng)
    if isinstance(started, PlanResult):
        return started
    gen, dist = started
    q: Config = tuple(problem.index(c) for c in problem.starts)
    goal = tuple(gen.goal)
    cap = max_steps if max_steps is not None else 20 * (problem.grid.width + problem.grid.height)
    prio = initial_priorities(gen, q)
    configs = [q]
    last = t0
    status, message = Status.SOLVED, ""
    while q != goal:
        now = time.perf_counter()
        if deadline is not None and now > deadline:
            status, message = Status.TIMEOUT, "the planning deadline passed"
            break
        if len(configs) > cap:
            status, message = Status.FAILED, f"PIBT did not reach the goals in {cap} steps"
            break
        if progress is not None and now - last > PROGRESS_EVERY_S:
            last = now
            at = sum(a == b for a, b in zip(q, goal, strict=True))
            progress({"phase": "pibt", "steps": len(configs) - 1, "at_goal": at,
                      "elapsed_s": now - t0})  # fmt: skip
        nxt = gen.step(q, order_of(prio))
        assert nxt is not None  # without constraints PIBT always returns a configuration
        q = nxt
        configs.append(q)
        prio = next_priorities(gen, prio, q)
    elapsed = time.perf_counter() - t0
    paths = to_paths(problem, configs) if status is Status.SOLVED else None
    steps = len(configs) - 1
    events = [
        Event(0, "search_started", f"PIBT: {problem.n} labelled robots"),
        Event(steps if paths is not None else 0, "finished" if paths is not None else "failed",
              f"{status}: {steps} steps" + (f" ({message})" if message else ""),
              level="INFO" if paths is not None else "WARN"),
    ]  # fmt: skip
    return PlanResult(status, "pibt", paths, elapsed, None, message=message or "pibt",
                      events=events, distances=dist)  # fmt: skip
