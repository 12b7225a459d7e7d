"""The thesis' joint A* (section 3.2): one search over the set of all robots' cells.

A state is the sorted tuple of the robots' flat cell indices (robots are interchangeable, so
the thesis' element-by-element ``isSameCluster`` becomes one hash lookup). A move takes one
robot one cell up, down, left or right into a free, unoccupied cell and costs 0.2. The search
ranks states by f = g + w h, both in cells; the thesis' heuristics take the thesis' weight
w = 5 by default (its pseudocode adds raw cell distances to g counted in 0.2 a move), our
``assignment`` w = 1 (``heuristics.default_weight``). The open list is a binary heap keyed
(f, h, -insertion): on equal f the deeper node (larger g, smaller h) and then the newest one
wins (``tie="lifo"``; ``"fifo"``, ``"fifo-f"`` are the alternatives measured in docs/astar.md).
The goal test is made when a state is popped (the thesis' step 1); closed states are never
reopened (its step 3); with a consistent heuristic (``heuristics.ADMISSIBLE``) and w = 1 the
first goal popped is optimal and the status is EXACT, otherwise SOLVED. A deadline gives
TIMEOUT with the statistics so far; ``progress`` receives the expansions, open size, best f
and elapsed time a few times a second.
"""

from __future__ import annotations

import bisect
import heapq
import time
from collections.abc import Callable

import numpy as np

from shapec.formers.astar import heuristics
from shapec.formers.astar.problem import (
    GridProblem,
    PlanningStopped,
    PlanResult,
    Status,
    diagnose,
    neighbour_table,
)
from shapec.trace import Event

State = tuple[int, ...]
#: Seconds between two progress reports.
PROGRESS_EVERY_S = 0.25
#: Stop (TIMEOUT, "state limit") when this many states have been generated: about 0.5 KB
#: each (the state tuple, its g, parent, h and heap entries), so this caps memory near 0.5 GB.
MAX_STATES = 1_000_000
TIE = "lifo"


class _Neighbours:
    """Free 4-neighbours of a flat cell (up, right, down, left), computed when first asked."""

    def __init__(self, problem: GridProblem) -> None:
        self.table = neighbour_table(problem)
        self.cache: dict[int, tuple[int, ...]] = {}

    def __getitem__(self, c: int) -> tuple[int, ...]:
        got = self.cache.get(c)
        if got is None:
            got = self.cache[c] = tuple(int(u) for u in self.table[c] if u >= 0)
        return got


class _Series:
    """Search statistics sampled every ``stride`` expansions; thinned to stay small."""

    LIMIT = 2048

    def __init__(self) -> None:
        self.stride = 16
        self.rows: list[tuple[int, int, int, float, float]] = []

    def sample(self, expansions: int, open_size: int, closed: int, f: float, t: float) -> None:
        self.rows.append((expansions, open_size, closed, f, t))
        if len(self.rows) > self.LIMIT:
            self.rows = self.rows[::2]
            self.stride *= 2

    def arrays(self) -> dict[str, tuple[np.ndarray, np.ndarray]]:
        if not self.rows:
            return {}
        a = np.array(self.rows, dtype=np.float64)
        x = a[:, 0].astype(np.int64)
        return {
            "search/open_size": (x, a[:, 1]),
            "search/closed_size": (x, a[:, 2]),
            "search/f": (x, a[:, 3]),
            "search/time_s": (x, a[:, 4]),
        }


def plan(
    problem: GridProblem,
    *,
    heuristic: str = "assignment",
    deadline: float | None = None,
    weight: float | None = None,
    max_expansions: int | None = None,
    rng: np.random.Generator | None = None,
    progress: Callable[[dict], None] | None = None,
    tie: str = TIE,
) -> PlanResult:
    """Search the joint state space; ``deadline`` is a ``time.perf_counter()`` value.

    ``weight``: w in f = g + w h (None: ``heuristics.default_weight(heuristic)``). ``rng`` is
    accepted for the former interface and unused: the search is deterministic.
    """
    del rng
    t0 = time.perf_counter()
    bad = diagnose(problem)
    if bad is not None:
        return PlanResult(bad[0], "joint", None, 0.0, heuristic, message=bad[1])
    try:
        h = heuristics.make(heuristic, problem, deadline)
    except PlanningStopped as stop:
        elapsed = time.perf_counter() - t0
        return PlanResult(stop.status, "joint", None, elapsed, heuristic, message=stop.message)
    start: State = tuple(sorted(problem.index(c) for c in problem.starts))
    goal: State = tuple(sorted(problem.index(c) for c in problem.goals))
    nbrs = _Neighbours(problem)
    table = h.table
    h0 = h.of_state(start)
    g_best: dict[State, int] = {start: 0}
    parent: dict[State, tuple[State, int, int] | None] = {start: None}
    h_of: dict[State, float] = {start: h0}
    closed: set[State] = set()
    counter = 0
    if weight is None:
        weight = heuristics.default_weight(heuristic)
    heap: list[tuple[float, float, int, int, State, float]] = [(weight * h0, h0, 0, 0, start, h0)]
    sign = -1 if tie == "lifo" else 1
    use_h = tie != "fifo-f"
    expansions = generated = 0
    series = _Series()
    status, message, found = Status.TIMEOUT, "", False
    last_report = t0
    while heap:
        f, _, _, g, state, hs = heapq.heappop(heap)
        if state in closed or g > g_best[state]:
            continue
        if state == goal:
            found = True
            break
        closed.add(state)
        expansions += 1
        if expansions % series.stride == 0:
            series.sample(expansions, len(heap), len(closed), f, time.perf_counter() - t0)
        now = time.perf_counter()
        if deadline is not None and now > deadline:
            message = "the planning deadline passed"
            break
        if progress is not None and now - last_report >= PROGRESS_EVERY_S:
            last_report = now
            progress({"phase": "joint", "expansions": expansions, "open": len(heap),
                      "closed": len(closed), "best_f": round(f, 3),
                      "elapsed_s": round(now - t0, 2)})  # fmt: skip
        if max_expansions is not None and expansions >= max_expansions:
            message = f"the expansion limit ({max_expansions}) was reached"
            break
        if len(g_best) > MAX_STATES:
            message = f"the state limit ({MAX_STATES:,} states) was reached"
            break
        occupied = set(state)
        g2 = g + 1
        for k, c in enumerate(state):
            if table is None:  # a per-state heuristic on many robots: one expansion can take
                now = time.perf_counter()  # seconds, so the clock and progress are per robot
                if deadline is not None and now > deadline:
                    break
                if progress is not None and now - last_report >= PROGRESS_EVERY_S:
                    last_report = now
                    progress({"phase": "joint", "expansions": expansions, "open": len(heap),
                              "closed": len(closed), "best_f": round(f, 3),
                              "elapsed_s": round(now - t0, 2),
                              "message": f"expanding a state: {k:,} of {len(state):,} robots' "
                                         "moves"})  # fmt: skip
            rest = state[:k] + state[k + 1 :]
            for nb in nbrs[c]:
                if nb in occupied:
                    continue
                s = list(rest)
                bisect.insort(s, nb)
                child: State = tuple(s)
                if child in closed or g_best.get(child, g2 + 1) <= g2:
                    continue
                generated += 1
                if table is not None:
                    hc = hs - float(table[c]) + float(table[nb])
                else:
                    hc = h_of.get(child)
                    if hc is None:
                        hc = h.of_state(child)
                        h_of[child] = hc
                g_best[child] = g2
                parent[child] = (state, c, nb)
                counter += sign
                key = hc if use_h else 0.0
                heapq.heappush(heap, (g2 + weight * hc, key, counter, g2, child, hc))
    elapsed = time.perf_counter() - t0
    if found:
        exact = heuristic in heuristics.ADMISSIBLE and (weight == 1.0 or heuristic == "dijkstra")
        status = Status.EXACT if exact else Status.SOLVED
    elif not heap and not message:
        status, message = Status.INFEASIBLE, "the search space was exhausted without a plan"
    series.sample(expansions, len(heap), len(closed), 0.0, elapsed)
    paths, events = _reconstruct(problem, parent, goal) if found else (None, [])
    events.insert(0, Event(0, "search_started", f"joint A*, heuristic {heuristic}"))
    end = Event(
        0 if paths is None else paths.shape[0] - 1,
        "finished" if found else "timeout" if status is Status.TIMEOUT else "infeasible",
        f"{status}: {expansions} expansions"  # no wall time: recordings are reproducible
        + (f" ({message})" if message else ""),
        level="INFO" if found else "WARN",
    )
    events.append(end)
    return PlanResult(
        status, "joint", paths, elapsed, heuristic, expansions, generated, message,
        sequential=True, events=events, series=series.arrays(), distances=h.dist,
    )  # fmt: skip


def _reconstruct(
    problem: GridProblem, parent: dict[State, tuple[State, int, int] | None], goal: State
) -> tuple[np.ndarray, list[Event]]:
    """Walk the parents back to the start and replay the moves with robot identities."""
    moves: list[tuple[int, int]] = []
    s = goal
    while (link := parent[s]) is not None:
        s, a, b = link
        moves.append((a, b))
    moves.reverse()
    robot_at = {problem.index(c): i for i, c in enumerate(problem.starts)}
    cur = [list(c) for c in problem.starts]
    frames = [np.array(cur, dtype=np.int64)]
    events: list[Event] = []
    for t, (a, b) in enumerate(moves, start=1):
        i = robot_at.pop(a)
        robot_at[b] = i
        cur[i] = list(problem.cell(b))
        frames.append(np.array(cur, dtype=np.int64))
        events.append(
            Event(t, "move", f"robot {i} {problem.cell(a)} -> {problem.cell(b)}", robot=i)
        )
    return np.stack(frames), events
