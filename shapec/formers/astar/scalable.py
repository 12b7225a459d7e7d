"""The ``scalable`` planner: unlabelled multi-robot paths for hundreds to thousands of robots.

Discrete time; each step every robot waits or moves one cell; no two robots in one cell, no
two robots swapping cells. Method:

1. True grid distances from every goal cell (BFS, scipy ``shortest_path``) and the bottleneck
   assignment B: the makespan lower bound.
2. Flow (``flow``): the least horizon T >= B with a feasible time-expanded max flow (galloping
   then bisection), then the min-cost flow at T (sum of costs), both by OR-Tools. The makespan
   is optimal; the sum of costs is measured against the assignment bound.
3. TSWAP (Okumura and Defago, AIJ 2023) when the network is too large, or the flow ran out
   of time, or ``refine=False``: the minimum-sum assignment among those meeting B, executed
   with target swaps. Each step a robot not on its target looks at its next cell on a
   shortest path (an unoccupied one if there is a choice). If a robot *on its target* stands
   there, the two swap targets; if the "wants the cell of" chain closes into a cycle, targets
   rotate along it. Then robots move, recursively along queues: a robot enters a cell that is
   free or vacated in the same step by a robot that moves (no vertex conflicts, no swaps, no
   rotations). Our addition, *hand-over on arrival*: when a robot reaches its target and a
   robot still under way has a shortest path through that cell, the arriving robot takes the
   other's deeper target at once.

Guarantees: every returned plan is valid (the flow plan is re-checked by the independent
validator before it is taken; the CLI checks again). On a connected free space with as many
goal cells as robots TSWAP reaches all targets (complete); a step cap and the deadline turn
any surprise into FAILED/TIMEOUT, never a hang.
"""

from __future__ import annotations

import sys
import time
from collections.abc import Callable

import numpy as np

from shapec.formers.astar import flow
from shapec.formers.astar.distances import FAR16, goal_rows
from shapec.formers.astar.measures import path_stats
from shapec.formers.astar.problem import (
    UNREACHABLE,
    GridProblem,
    PlanningStopped,
    PlanResult,
    Status,
    bottleneck_assignment,
    cost_matrix,
    diagnose,
    neighbour_table,
)
from shapec.formers.astar.validate import validate_plan
from shapec.trace import Event

#: Robot stays put.
STAY = -1
#: Largest time-expanded network (move arcs) the flow planner builds; beyond it TSWAP plans
#: alone (1,000 robots on 64 x 64 need about 0.4 M arcs).
MAX_FLOW_EDGES = 4_000_000
#: The min-cost flow's expected seconds per move arc (OR-Tools cost scaling, measured on
#: 1,000-robot networks on a loaded core); it is skipped when it would not end before the
#: deadline, and the max flow's plan is taken.
MCF_SECONDS_PER_EDGE = 2e-5
#: Up to this many robots TSWAP plans first (under 0.3 s) and the flow plan replaces it only
#: when better on (makespan, sum of costs): of equally good plans TSWAP's is kept, whose robots
#: follow one another straight, which the executed pymunk world handles best.
TSWAP_FIRST = 200
#: The max flow's expected seconds per move arc (OR-Tools push-relabel, one C call that
#: cannot see the clock: 4.0 s for gear's 1.6 M arcs on a loaded core), and the assignment's
#: per cost-matrix entry (0.5 s for 1,148 x 1,148). A phase that would end past the deadline
#: is not started.
MAX_FLOW_SECONDS_PER_EDGE = 2.5e-6
ASSIGNMENT_SECONDS_PER_ENTRY = 4e-7
#: The robots x goals cost matrix, per entry: 10,000 x 10,000 from compact rows took 5.8 s
#: at a load of 13 (a column gather and a transpose); a matrix that would end past the
#: deadline is not started.
COST_SECONDS_PER_ENTRY = 6e-8
#: Beyond this many robots the bottleneck assignment is skipped (see ``plan``).
BOTTLENECK_MAX_ROBOTS = 3000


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
            # In int64: compact uint16 rows would wrap in the sum.
            d_to_v = self.dist[jv][pos].astype(np.int64)  # every robot to v (v is goal jv)
            d_v_goal = self.dist[tgt, v].astype(np.int64)  # from v on to each own target
            d_goal = self.dist[tgt, pos].astype(np.int64)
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


def _flow_plan(
    problem: GridProblem, lower: int, deadline: float | None, max_edges: int,
    note: Callable[[str], None],
) -> np.ndarray | None:  # fmt: skip
    """The makespan-optimal flow plan (flat cells per step), or None to fall back on TSWAP.

    Galloping then bisection over the horizon from the bottleneck bound (feasibility is
    monotone in T); then the min-cost flow at the least T when its estimated time fits before
    the deadline, else the max flow's own plan (the same makespan, a costlier sum).
    """
    fp = flow.FlowPlanner(problem)
    lo, step, found = lower, 1, None
    while found is None:
        if deadline is not None and time.perf_counter() > deadline:
            note("flow: the deadline passed during the horizon search")
            return None
        te = fp.network(lo + step - 1)
        if te.n_edges > max_edges:
            note(f"flow skipped ({te.n_edges:,} edges > {max_edges:,} at horizon {te.T})")
            return None
        if not _fits(deadline, MAX_FLOW_SECONDS_PER_EDGE * te.n_edges):
            note("flow: no time for a max flow before the deadline")
            return None
        x = te.max_flow()
        if x is not None:
            found = (te, x)
        else:
            lo, step = lo + step, 2 * step
    hi_te, hi_x = found
    hi = hi_te.T
    while lo < hi:  # the least feasible horizon is in [lo, hi]; hi is feasible
        if deadline is not None and time.perf_counter() > deadline:
            break
        mid = (lo + hi) // 2
        te = fp.network(mid)
        if not _fits(deadline, MAX_FLOW_SECONDS_PER_EDGE * te.n_edges):
            break
        x = te.max_flow()
        if x is not None:
            hi, hi_te, hi_x = mid, te, x
        else:
            lo = mid + 1
    te, x = hi_te, hi_x
    left = None if deadline is None else deadline - time.perf_counter()
    estimate = MCF_SECONDS_PER_EDGE * te.n_edges
    if left is None or estimate < left:
        best = te.min_cost_flow()
        if best is not None:
            note(f"flow: min-cost flow at makespan {te.T}")
            return te.paths(best)
    note(f"flow: max flow at makespan {te.T} (no time for the min-cost flow)")
    return te.paths(x)


def plan(
    problem: GridProblem,
    *,
    deadline: float | None = None,
    rng: np.random.Generator | None = None,
    max_steps: int | None = None,
    refine: bool = True,
    max_flow_edges: int = MAX_FLOW_EDGES,
    progress: Callable[[dict], None] | None = None,
) -> PlanResult:
    """Plan for all robots; ``deadline`` is a ``time.perf_counter()`` value.

    ``rng`` is accepted for the former interface; the planner is deterministic. ``refine=False``
    returns the TSWAP plan alone; otherwise the flow plan is tried first (when its network has
    at most ``max_flow_edges`` arcs) and TSWAP is the fallback. ``progress`` receives a dict
    (``phase``, ``elapsed_s``, ``message``) at each phase change.
    """
    del rng
    t0 = time.perf_counter()
    bad = diagnose(problem)
    if bad is not None:
        return PlanResult(bad[0], "scalable", None, 0.0, message=bad[1])
    events: list[Event] = []

    def note(text: str, phase: str = "flow") -> None:
        events.append(Event(0, phase, text))
        if progress is not None:
            progress({"phase": phase, "elapsed_s": time.perf_counter() - t0, "message": text})

    try:
        dist = goal_rows(problem, deadline, progress)
    except PlanningStopped as stop:
        elapsed = time.perf_counter() - t0
        return PlanResult(stop.status, "scalable", None, elapsed, message=stop.message)
    if not _fits(deadline, COST_SECONDS_PER_ENTRY * problem.n**2):
        return PlanResult(Status.TIMEOUT, "scalable", None, time.perf_counter() - t0,
                          message="the planning deadline passed (cost matrix)",
                          distances=dist)  # fmt: skip
    cost = cost_matrix(problem, dist)
    if cost.dtype == np.uint16 and problem.n <= BOTTLENECK_MAX_ROBOTS:
        # compact rows: their own unreachable value (the greedy assignment of many robots
        # takes them as they are: 65,535 is dearer than any distance all the same)
        cost = np.where(cost == FAR16, UNREACHABLE, cost.astype(np.int32))
    if problem.n <= BOTTLENECK_MAX_ROBOTS and not _fits(
        deadline, ASSIGNMENT_SECONDS_PER_ENTRY * cost.size
    ):
        return PlanResult(Status.TIMEOUT, "scalable", None, time.perf_counter() - t0,
                          message="the planning deadline passed (assignment)",
                          distances=dist)  # fmt: skip
    if problem.n > BOTTLENECK_MAX_ROBOTS:
        # The bottleneck's matchings over up to N^2 pairs take minutes at 10,000 robots, the
        # minimum-sum assignment 13 s in one call the clock cannot stop (35 s under load),
        # TSWAP's Python steps most of a second: a greedy assignment, then compiled PIBT.
        from shapec.formers.astar.kernels import greedy_assignment

        goal_of = greedy_assignment(cost)
        total = int(cost[np.arange(problem.n), goal_of].astype(np.int64).sum())
        del cost
        return _assigned(problem, dist, goal_of, total, deadline, progress, t0)
    else:
        try:
            b, total, goal_of = bottleneck_assignment(cost, deadline, progress)
        except PlanningStopped as stop:
            return PlanResult(stop.status, "scalable", None, time.perf_counter() - t0,
                              message=stop.message, distances=dist)  # fmt: skip
    if deadline is not None and time.perf_counter() > deadline:
        return PlanResult(Status.TIMEOUT, "scalable", None, time.perf_counter() - t0,
                          message="the planning deadline passed (assignment)",
                          distances=dist, makespan_bound=b)  # fmt: skip
    n = problem.n
    note(f"scalable: {n} robots, bottleneck {b}, sum {total}", "search_started")
    flat, status, message, method = None, Status.SOLVED, "", "flow"
    cap = max_steps if max_steps is not None else 4 * (b + n) + 64
    base = None
    if not refine or n <= TSWAP_FIRST:
        base, status, message = _tswap(problem, dist, goal_of, cap, deadline)
        if base is not None:
            note(f"TSWAP plan: makespan {base.shape[0] - 1}", "tswap")
            if _stats(problem, base) == (b, total):
                refine = False  # at both bounds already: nothing to gain
    if refine and b > 0:
        flat = _flow_plan(problem, b, deadline, max_flow_edges, note)
        if flat is not None and not _valid(problem, flat):
            note("flow: the plan failed the validator (a bug); falling back on TSWAP")
            flat = None
        if flat is not None and base is not None and _stats(problem, flat) >= _stats(problem, base):
            flat = None
    if flat is not None:
        status, message = Status.SOLVED, ""
    elif base is not None:
        flat, method = base, "tswap"
    if flat is None and base is None and status is Status.SOLVED:
        method = "tswap"
        flat, status, message = _tswap(problem, dist, goal_of, cap, deadline)
        if flat is not None:
            note(f"TSWAP plan: makespan {flat.shape[0] - 1}", "tswap")
    if flat is None and deadline is not None and time.perf_counter() > deadline:
        status, message = Status.TIMEOUT, message or "the planning deadline passed"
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
        status,
        "scalable",
        paths,
        elapsed,
        None,
        message=message or method,
        events=events,
        distances=dist,
        makespan_bound=b,
    )


def _assigned(
    problem: GridProblem, dist: np.ndarray, goal_of: np.ndarray, total: int,
    deadline: float | None, progress: Callable[[dict], None] | None, t0: float,
) -> PlanResult:  # fmt: skip
    """Many robots: a greedy assignment, then compiled PIBT with TSWAP's target swaps
    (``kernels.target_swaps``) to the goal cells, then the LNS on the final assignment; when
    PIBT does not get there, LaCAM* (``lacam``) on the assignment, which is complete."""
    from shapec.formers.astar import kernels, lacam, lns, pibt

    kernels.permute_rows(dist, goal_of)  # row i: robot i's goal (in place: no second table)
    goals = tuple(problem.goals[int(g)] for g in goal_of)
    labelled = GridProblem(problem.grid, problem.starts, goals, labelled=True)
    text = f"a greedy assignment (sum {total:,}), then PIBT with target swaps"
    gen = pibt.Generator(labelled, dist, 0)
    q = np.array([problem.index(c) for c in problem.starts], dtype=np.int32)
    occ = np.full(dist.shape[1], -1, dtype=np.int32)
    prio = pibt.initial_priorities(gen, q, by_depth=False)  # goals swap: depth means little
    configs, cap = [q], 8 * (problem.grid.width + problem.grid.height)
    stop = None if deadline is None else deadline - lacam.FINISH_S
    while not np.array_equal(q, gen.goal) and len(configs) <= cap:
        if stop is not None and time.perf_counter() > stop:
            break
        order = pibt.order_of(prio)
        kernels.target_swaps(q, order, dist, gen.grad, gen.nbr, gen.goal, gen.owner, occ)
        q = gen.next(q, order)
        configs.append(q)
        prio = pibt.next_priorities(gen, prio, q)
    if not np.array_equal(q, gen.goal):
        # Restart from the starts as a labelled problem on the goals reached so far.
        labelled = GridProblem(problem.grid, problem.starts,
                               tuple(problem.cell(c) for c in gen.goal), labelled=True)  # fmt: skip
        r = lacam.plan(labelled, deadline=deadline, rng=np.random.default_rng(0),
                       progress=progress, dist=dist)  # fmt: skip
        text = (f"a greedy assignment (sum {total:,}); PIBT with target swaps did not "
                f"arrive in {len(configs) - 1} steps; then LaCAM* on it")  # fmt: skip
        r.planner, r.message = "scalable", f"{text}: {r.message}"
    else:
        flat = np.array(configs, dtype=np.int32)
        first = (time.perf_counter() - t0, lacam.soc_of(flat))
        entries = (flat.shape[0] + lns.SLACK) * dist.shape[1]
        keep = lacam.FINISH_S_PER_CELL * flat.size  # the finishing step's time (``lacam``)
        fits = entries <= lns.MAX_TABLE_ENTRIES
        if stop is not None and fits and _fits(stop - keep, lns.BUILD_S_PER_ENTRY * entries):
            ref = lns.Refiner(flat, gen.goal.copy(), dist, gen.nbr, np.random.default_rng(0))
            ref.run(stop - keep)
            better = ref.flat()
            if ref.sum_of_costs < first[1] and lns.conflict_free(better, gen.nbr, gen.goal):
                flat = better
                text += f", then the LNS ({ref.kept:,} of {ref.iterations:,} improved)"
        w = problem.grid.width
        r = PlanResult(Status.SOLVED, "scalable", kernels.xy_paths(flat, w), 0.0,
                       message=text, distances=dist)  # fmt: skip
        r.first_solution_s, r.first_sum_of_costs = first
        r.events.append(Event(flat.shape[0] - 1, "finished", f"SOLVED: {flat.shape[0] - 1} steps"))
    r.plan_time_s = time.perf_counter() - t0
    r.events.insert(0, Event(0, "search_started", f"scalable: {problem.n} robots, {text}"))
    return r


def _fits(deadline: float | None, seconds: float) -> bool:
    """Whether a phase expected to take ``seconds`` ends before ``deadline``."""
    return deadline is None or time.perf_counter() + seconds <= deadline


def _stats(problem: GridProblem, flat: np.ndarray) -> tuple[int, int]:
    """(makespan, sum of costs) of a plan in flat cells."""
    w = problem.grid.width
    s = path_stats(np.stack([flat % w, flat // w], axis=2), sequential=False)
    return int(s["makespan"]), int(s["sum_of_costs"])


def _valid(problem: GridProblem, flat: np.ndarray) -> bool:
    w = problem.grid.width
    paths = np.stack([flat % w, flat // w], axis=2)
    return bool(validate_plan(problem.grid, problem.starts, problem.goals, paths))
