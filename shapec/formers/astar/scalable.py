"""The ``scalable`` planner: unlabelled multi-robot paths for hundreds to thousands of robots.

Discrete time; each step every robot waits or moves one cell; no two robots in one cell, no
two robots swapping cells. Method:

1. True grid distances from every goal cell (BFS, scipy ``shortest_path``).
2. Assignment: the minimum-sum assignment among those whose longest distance equals the
   bottleneck value B (the makespan lower bound): the cheapest assignment that meets it.
3. TSWAP-style execution (Okumura and Defago, AIJ 2023), fast and complete. Each step a robot
   not on its target looks at its next cell on a shortest path (an unoccupied one if there is
   a choice). If a robot *on its target* stands there, the two swap targets (the blocker is
   already a step along the path, so the sum of distances is unchanged); if the "wants the
   cell of" chain closes into a cycle, targets rotate along it. Then robots move, recursively
   along queues: a robot enters a cell that is free or vacated in the same step by a robot
   that moves, never one whose occupant stays, nor the cell of a robot entering its own (so
   no vertex conflicts, no swaps, no rotations). Our addition, *hand-over on arrival*: when a
   robot reaches its target and a robot still under way has a shortest path through that
   cell, the arriving robot takes the other's deeper target at once (the swap TSWAP would
   make later, made before anybody waits); it cut the sum-of-costs gap from 27% to 4-10%.
4. Flow refinement, when the time-expanded network is small (``MAX_FLOW_EDGES``) and it
   finishes within ``REFINE_SECONDS``: the least makespan T between B and TSWAP's is found by
   max flow (``flow.TimeExpanded.feasible``), and a min-cost flow for T (HiGHS simplex; moves
   cost slightly more the later they happen) gives the plan; it replaces TSWAP's when it is
   better on (makespan, sum of costs).

Guarantees: every returned plan is valid (the flow plan is re-checked by the independent
validator before it is taken; the CLI checks again). On a connected free space with as many
goal cells as robots TSWAP reaches all targets (complete); a step cap and the deadline turn
any surprise into FAILED/TIMEOUT, never a hang. When the refinement runs, the makespan is
*optimal* (the least T with a feasible flow); the sum of costs is not proven optimal but measured
within 0.2% of the assignment bound on 100-robot blocks. Without refinement (large
instances) nothing is optimal; makespan and sum of costs are always reported beside their
lower bounds so the gap is visible. Cost: one BFS per goal cell, then O(makespan x robots)
Python steps; the refinement adds an LP of about 10 x cells x makespan variables.
"""

from __future__ import annotations

import sys
import time

import numpy as np

from shapec.formers.astar import flow
from shapec.formers.astar.measures import path_stats
from shapec.formers.astar.problem import (
    GridProblem,
    PlanResult,
    Status,
    bottleneck_assignment,
    cost_matrix,
    diagnose,
    goal_distances,
    neighbour_table,
)
from shapec.formers.astar.validate import validate_plan
from shapec.trace import Event

#: Robot stays put.
STAY = -1
#: Largest time-expanded network (edges) the min-cost flow refinement is tried on; beyond
#: it HiGHS takes longer than the TSWAP plan is worth improving (measured: 50k edges 2.4 s).
MAX_FLOW_EDGES = 120_000
#: Seconds the min-cost flow may take before the TSWAP plan is kept (300 robots: 2-12 s).
REFINE_SECONDS = 20.0


class _Tswap:
    """The mutable state of one TSWAP execution."""

    def __init__(self, problem: GridProblem, dist: np.ndarray, goal_of: np.ndarray) -> None:
        self.dist = dist
        self.nbrs = neighbour_table(problem).tolist()
        self.pos = [problem.index(c) for c in problem.starts]
        self.target = [int(goal_of[i]) for i in range(problem.n)]  # goal index per robot
        self.goal_cell = [problem.index(c) for c in problem.goals]
        self.occ = {c: i for i, c in enumerate(self.pos)}
        self.dist_rows = [dist[j] for j in range(dist.shape[0])]

    def at_target(self, i: int) -> bool:
        return self.pos[i] == self.goal_cell[self.target[i]]

    def next_cell(self, i: int) -> int:
        """A neighbour one step nearer the target; an unoccupied one when there is a choice."""
        row = self.dist_rows[self.target[i]]
        here = self.pos[i]
        best = -1
        d = row[here]
        for nb in self.nbrs[here]:
            if nb >= 0 and row[nb] == d - 1:
                if nb not in self.occ:
                    return nb
                if best < 0:
                    best = nb
        return best

    def swap_targets(self, order: list[int]) -> None:
        """TSWAP's target exchange and deadlock rotation, robot by robot."""
        for i in order:
            if self.at_target(i):
                continue
            u = self.next_cell(i)
            j = self.occ.get(u)
            if j is None:
                continue
            if self.at_target(j):
                self.target[i], self.target[j] = self.target[j], self.target[i]
                continue
            self._rotate_if_cycle(i, j)

    def _rotate_if_cycle(self, i: int, j: int) -> None:
        chain = [i]
        seen = {i}
        k = j
        while True:
            if self.at_target(k) or k in seen:
                break
            chain.append(k)
            seen.add(k)
            nxt = self.occ.get(self.next_cell(k))
            if nxt is None:
                return
            if nxt == i:
                # Each robot takes the previous one's target: every one is a step nearer it.
                targets = [self.target[a] for a in chain]
                for a, t in zip(chain[1:] + chain[:1], targets, strict=True):
                    self.target[a] = t
                return
            k = nxt

    def move_all(self, order: list[int]) -> int:
        """One synchronous step with followers; returns how many robots moved."""
        decided: dict[int, int] = {}  # robot -> new cell or STAY
        old_occ = self.occ
        for i in order:
            if i not in decided:
                self._decide(i, decided, old_occ, set())
        moved = 0
        new_occ: dict[int, int] = {}
        for i in range(len(self.pos)):
            d = decided.get(i, STAY)
            if d != STAY:
                self.pos[i] = d
                moved += 1
            new_occ[self.pos[i]] = i
        self.occ = new_occ
        return moved

    def _candidates(self, i: int) -> list[int]:
        """Neighbours one step nearer the target: unoccupied ones first, in table order."""
        row = self.dist_rows[self.target[i]]
        here = self.pos[i]
        d = row[here] - 1
        near = [nb for nb in self.nbrs[here] if nb >= 0 and row[nb] == d]
        return [nb for nb in near if nb not in self.occ] + [nb for nb in near if nb in self.occ]

    def _decide(self, i: int, decided: dict[int, int], occ: dict[int, int], busy: set[int]) -> int:
        """Robot i's move this step: a free unclaimed cell, or a cell its occupant vacates."""
        decided[i] = STAY
        if self.at_target(i):
            return STAY
        busy.add(i)
        choice = STAY
        for u in self._candidates(i):
            if u in self._claimed:
                continue
            j = occ.get(u)
            if j is not None:
                if j in busy:  # j waits for us: a cycle of followers, nobody in it moves
                    continue
                if j not in decided:
                    self._decide(j, decided, occ, busy)
                if decided[j] == STAY or u in self._claimed:
                    continue
            choice = u
            break
        busy.discard(i)
        if choice != STAY:
            self._claimed.add(choice)
        decided[i] = choice
        return choice

    _claimed: set[int]

    def step(self, order: list[int]) -> list[int]:
        """One time step; returns the robots that arrived on their targets in it."""
        self.swap_targets(order)
        self._claimed = set()
        before = list(self.pos)
        self.move_all(order)
        return [i for i in order if self.pos[i] != before[i] and self.at_target(i)]

    def hand_over(self, arrived: list[int]) -> None:
        """Give a robot that just arrived a deeper target that another robot would pass it for.

        When robot b reaches its target v and some robot a, still under way, has a shortest
        path to its target g_a through v, b takes g_a and a takes v: the sum of distances is
        unchanged, but b goes on at once instead of waiting on v until a pushes it along
        (TSWAP's swap, made when b arrives rather than when a bumps into it).
        """
        if not arrived:
            return
        pos = np.array(self.pos)
        tgt = np.array(self.target)
        for b in arrived:
            if not self.at_target(b):
                continue
            v = self.pos[b]
            jv = self.target[b]
            d_to_v = self.dist[jv][pos]  # distance of every robot to v (v is goal jv)
            d_v_goal = self.dist[tgt, v]  # from v on to each robot's own target
            d_goal = self.dist[tgt, pos]
            cand = (d_v_goal > 0) & (d_to_v + d_v_goal == d_goal)
            cand[b] = False
            if not cand.any():
                continue
            a = int(np.argmax(np.where(cand, d_v_goal, -1)))
            self.target[a], self.target[b] = jv, self.target[a]
            tgt[a], tgt[b] = self.target[a], self.target[b]


def _tswap(
    problem: GridProblem, dist: np.ndarray, goal_of: np.ndarray, cap: int, deadline: float | None
) -> tuple[np.ndarray | None, Status, str]:
    """Run TSWAP to the end: (flat cells per step, status, message)."""
    ts = _Tswap(problem, dist, goal_of)
    n = problem.n
    # Followers are decided recursively along queues, which can be as long as the swarm.
    sys.setrecursionlimit(max(sys.getrecursionlimit(), 4 * n + 1000))
    frames = [list(ts.pos)]
    ts.hand_over([i for i in range(n) if ts.at_target(i)])
    while not all(ts.at_target(i) for i in range(n)):
        if len(frames) > cap:
            return None, Status.FAILED, f"TSWAP found no plan within {cap} steps"
        if deadline is not None and time.perf_counter() > deadline:
            return None, Status.TIMEOUT, "the planning deadline passed"
        # Farthest first: robots with the longest way left get the contested cells.
        remaining = [int(ts.dist_rows[ts.target[i]][ts.pos[i]]) for i in range(n)]
        order = sorted(range(n), key=lambda i: -remaining[i])
        ts.hand_over(ts.step(order))
        frames.append(list(ts.pos))
    return np.array(frames, dtype=np.int64), Status.SOLVED, ""


def _refine(
    problem: GridProblem, lower: int, upper: int, deadline: float | None, max_edges: int
) -> tuple[np.ndarray | None, str]:
    """The least makespan T in [lower, upper] (max flow) and a min-cost flow plan for it."""
    nbr = neighbour_table(problem)
    for horizon in range(lower, upper + 1):
        te = flow.TimeExpanded(problem, nbr, horizon)
        if te.n_edges > max_edges:
            return None, f"flow refinement skipped ({te.n_edges:,} edges > {max_edges:,})"
        if deadline is not None and time.perf_counter() > deadline:
            return None, "flow refinement skipped (deadline)"
        if te.feasible():
            break
    else:
        return None, "flow refinement found no shorter horizon"
    # Moves cost a little more the later they happen (below one move over the whole plan),
    # so robots go deep at once instead of sitting on goal cells until pushed along.
    late = 0.5 / max(horizon, 1)
    moving = te.node_cell[te.tail] != te.node_cell[te.head]
    te.cost = te.cost + np.where(moving, late * te.node_layer[te.tail], 0.0)
    left = None if deadline is None else deadline - time.perf_counter()
    x = te.min_cost_flow(left)
    if x is None:
        return None, "flow refinement did not finish"
    return te.paths(x), f"min-cost flow at makespan {horizon}"


def plan(
    problem: GridProblem,
    *,
    deadline: float | None = None,
    rng: np.random.Generator | None = None,
    max_steps: int | None = None,
    refine: bool = True,
    max_flow_edges: int = MAX_FLOW_EDGES,
    refine_seconds: float = REFINE_SECONDS,
) -> PlanResult:
    """Plan for all robots; ``deadline`` is a ``time.perf_counter()`` value.

    ``rng`` is accepted for the former interface; the planner is deterministic (robots are
    processed farthest-from-target first, ties by index). ``refine=False`` returns the TSWAP
    plan alone.
    """
    del rng
    t0 = time.perf_counter()
    bad = diagnose(problem)
    if bad is not None:
        return PlanResult(bad[0], "scalable", None, 0.0, message=bad[1])
    dist = goal_distances(problem)
    cost = cost_matrix(problem, dist)
    b, total, goal_of = bottleneck_assignment(cost)
    n = problem.n
    events = [Event(0, "search_started", f"scalable: {n} robots, bottleneck {b}, sum {total}")]
    cap = max_steps if max_steps is not None else 4 * (b + n) + 64
    flat, status, message = _tswap(problem, dist, goal_of, cap, deadline)
    method = "tswap"
    if flat is not None:
        events.append(Event(0, "tswap", f"TSWAP plan: makespan {flat.shape[0] - 1}"))
    if flat is not None and refine and flat.shape[0] - 1 > 0:
        limit = time.perf_counter() + refine_seconds
        limit = limit if deadline is None else min(limit, deadline)
        better, note = _refine(problem, b, flat.shape[0] - 1, limit, max_flow_edges)
        events.append(Event(0, "refine", note))
        if better is not None and _better(problem, better, flat):
            flat, method = better, "flow"
    elapsed = time.perf_counter() - t0
    w = problem.grid.width
    paths = np.stack([flat % w, flat // w], axis=2) if flat is not None else None
    events.append(
        Event(
            0 if paths is None else paths.shape[0] - 1,
            "finished" if paths is not None else status.value.lower(),
            # No wall time in the text: the same seed must give the same recording.
            f"{status} ({method}): {0 if paths is None else paths.shape[0] - 1} steps"
            + (f" ({message})" if message else ""),
            level="INFO" if paths is not None else "WARN",
        )
    )
    return PlanResult(
        status, "scalable", paths, elapsed, None, message=message or method, events=events
    )


def _better(problem: GridProblem, cand: np.ndarray, base: np.ndarray) -> bool:
    """True when the candidate plan is valid and beats the base on (makespan, sum of costs)."""
    w = problem.grid.width
    paths = np.stack([cand % w, cand // w], axis=2)
    if not validate_plan(problem.grid, problem.starts, problem.goals, paths):
        return False  # a guard only: the flow plan is valid by construction
    a = path_stats(paths, sequential=False)
    b = path_stats(np.stack([base % w, base // w], axis=2), sequential=False)
    return (a["makespan"], a["sum_of_costs"]) < (b["makespan"], b["sum_of_costs"])
