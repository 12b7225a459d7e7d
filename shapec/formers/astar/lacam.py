"""LaCAM* (Okumura, IJCAI 2023 / AAMAS 2024): anytime search over configurations, PIBT inside.

The high level is a depth-first search over configurations (every robot's cell). Each node
keeps a lazily grown low-level tree of constraints ("robot i goes to cell v next"), in
priority order, candidates shuffled by the seeded generator; visiting a node pops one
constraint set and asks PIBT (``kernels.pibt_step``, with the swap operation) for a
successor that meets it. The search itself is compiled over flat arrays (``space.Space``: a
batch of node visits per call, the clock and the LNS looked at between calls). With no
constraints it is exactly PIBT, so the first solution comes at PIBT's speed; the constraints
make the search complete (on a finite graph it finds a solution or proves there is none).

The anytime part (LaCAM*): every node has a cost g (sum over steps of the robots not resting
on their goal) and h (the sum of the robots' distances to their goals). A successor that is
already known adds an edge and re-runs Dijkstra from there (cheaper parents propagate,
``space._rewrite``); after the first goal the search goes on, prunes nodes with f = g + h no
better than the best goal, now and then restarts from the initial configuration (probability
0.1 on a revisit) or a random open node (0.01), and keeps the goal's cheapest parent chain. It
stops at the deadline (checked between batches of about ``VISIT_CALL_S``), at the node limit,
or when the open list is empty (the best plan is then optimal for that cost). The plan is the
goal's chain of parents.

Goals packed into a cluster (``clustered``: a dense block, an organism's body) are where PIBT
forward fills the rim first and walls the inside off (first plans 22 x the bound on the
1,000-agent dense blocks of ``benchmarks/astar_scale.py``). Read backwards, the same problem
is a crowd leaving the block, which PIBT does well; a plan reversed in time is as valid (vertex
and swap conflicts are symmetric in time). So on clustered goals LaCAM first plans the
reversed problem (``_reversed_plan``, up to ``REVERSE_SHARE`` of the time left): 2.6 x the
bound in under a second, the first plan. Its robots all arrive at about its makespan, so
next the whole plan is redone by prioritized planning from the inside out (``_inside_out``:
the deepest goals first, each robot by space-time A* against those before it; ``lns``), 1.9-2.0
x when its rounds fit the time; then the LNS and the forward search (pruned by the plan's
cost) share the rest as usual.
"""

from __future__ import annotations

import time
from collections.abc import Callable

import numpy as np

from shapec.formers.astar import kernels, lns, pibt, space
from shapec.formers.astar.distances import agent_distances
from shapec.formers.astar.pibt import (
    PROGRESS_EVERY_S,
    Generator,
    initial_priorities,
    order_of,
    start,
)
from shapec.formers.astar.problem import (
    GridProblem,
    PlanningStopped,
    PlanResult,
    Status,
    neighbour_table,
)
from shapec.trace import Event

#: Memory for the explored configurations (``space.Space``: the cells packed, 12 bits a robot
#: on 64 x 64, 16 on 256 x 256, and a checkpoint's share of a priority order,
#: ``space.node_bytes``): 1,000 robots on 64 x 64 stop at 360,902 nodes ("node limit"),
#: 10,000 on 256 x 256 at 29,090.
MAX_NODE_BYTES = 600_000_000
#: Seconds of node visits per compiled call (``space.Space.visit``) between looks at the clock.
VISIT_CALL_S = 0.01
#: After the first plan, LaCAM* and the LNS (``lns``) take turns: these slices, in seconds.
LACAM_SLICE_S = 0.05
LNS_SLICE_S = 0.2
#: Seconds kept before the deadline to finish the plan (choose the best, check an LNS plan,
#: convert it to paths), plus per agent and step of it (``pibt.FINISH_S_PER_CELL``).
FINISH_S = 0.1
FINISH_S_PER_CELL = pibt.FINISH_S_PER_CELL

#: Goals count as clustered when at least this share lies two steps or more inside the goal
#: cells (``kernels.goal_depth``): 0.87 on a 1,000-cell dense block, about 0.005 for 1,000
#: uniform random goals on 64 x 64.
CLUSTERED_SHARE = 0.25
#: The reversed problem's first plans (``REVERSE_TRIES`` seeds) may take this share of the
#: time left.
REVERSE_SHARE = 0.4
REVERSE_TRIES = 1
#: Then prioritized planning from the inside out (``_inside_out``) may take this share.
PP_SHARE = 0.95
#: Its own distance table (to the starts) is freed before the forward one is built; when the
#: caller holds the forward table already, the two stand side by side: then up to this size.
REVERSE_MAX_BYTES = 600_000_000


def plan(
    problem: GridProblem,
    *,
    deadline: float | None = None,
    rng: np.random.Generator | None = None,
    progress: Callable[[dict], None] | None = None,
    anytime: bool = True,
    max_nodes: int | None = None,
    dist: np.ndarray | None = None,
    reverse: bool = True,
    refine: bool = True,
) -> PlanResult:
    """Search to a configuration with every robot on its own goal (labelled problems).

    ``anytime`` (LaCAM*) goes on improving the plan until ``deadline``; without it the first
    plan found is returned at once. ``max_nodes``: the node limit (default from
    ``MAX_NODE_BYTES``); ``dist``: the agents' distance rows when the caller has them;
    ``reverse``: on clustered goals, seed the search with the reversed problem's plan;
    ``refine=False``: LaCAM* alone after the first plan, no LNS (``benchmarks/astar_scale.py
    --node-rate``).
    """
    t0 = time.perf_counter()
    rng = rng if rng is not None else np.random.default_rng(0)
    seed = None
    if reverse and clustered(problem):
        seed = _reversed_plan(problem, deadline, rng, dist is None, _tagged(progress, t0))
    started = start(problem, "lacam", t0, deadline, rng, dist, progress)
    if isinstance(started, PlanResult):
        return started
    gen, dist = started
    if max_nodes is None:
        size = space.node_bytes(max(problem.n, 1), dist.shape[1])
        max_nodes = max(1000, int(MAX_NODE_BYTES // size))
    s = space.Space(problem.n, dist.shape[1], max_nodes, int(rng.integers(2**63)))
    q0 = np.array([problem.index(c) for c in problem.starts], dtype=np.int32)
    root_order = order_of(initial_priorities(gen, q0))
    pibt_arrays = gen.arrays()
    s.add_root(q0, root_order, gen.goal, dist, pibt_arrays)
    first: tuple[float, int] | None = None  # seconds, sum of costs of the first plan
    refiner: lns.Refiner | None = None
    slice_end, best_g = 0.0, 2**62
    if seed is not None:  # the reversed problem's plan: the first plan, refined at once
        first = (time.perf_counter() - t0, soc_of(seed))
        if progress is not None:
            text = f"the first plan (reversed): sum of costs {first[1]:,}"
            progress({"phase": "reversed", "elapsed_s": first[0], "best_cost": first[1],
                      "message": text})  # fmt: skip
        refiner = _refiner(seed, gen, dist, rng, deadline)
        if refiner is None or not anytime:
            return _seed_result(problem, seed, first, dist, t0)
        _inside_out(refiner, gen, deadline, _tagged(progress, t0))
        slice_end = time.perf_counter() + LACAM_SLICE_S
        s.st[space.FIRST] = 1
    status, message = Status.INFEASIBLE, "every constraint of every configuration was tried"
    last, budget = t0, 16
    # The plan is assembled (and an LNS plan checked) after the search: keep time for it.
    stop = None if deadline is None else deadline - FINISH_S
    if stop is not None and seed is not None:  # assembling a plan this long takes time too
        stop -= FINISH_S_PER_CELL * seed.size
    while True:
        now = time.perf_counter()
        if stop is not None and now > stop:
            status, message = Status.TIMEOUT, "the planning deadline passed"
            break
        best = int(s.st[space.BEST])
        if progress is not None and now - last > PROGRESS_EVERY_S:
            last = now
            progress({"phase": "lacam*" if best >= 0 else "lacam", "nodes": s.nodes,
                      "visits": int(s.st[space.VISITS]), "at_goal": int(s.st[space.TOP]),
                      "elapsed_s": now - t0,
                      "best_cost": int(s.g[best]) if best >= 0 else None})  # fmt: skip
        if refiner is not None:  # LaCAM*'s g never exceeds a plan's sum of arrival times
            s.st[space.BOUND] = refiner.sum_of_costs
        if refiner is not None and now > slice_end:
            # LaCAM*'s slice is over: the LNS refines the best plan for four times as long.
            if best >= 0 and s.g[best] < best_g:  # a cheaper chain: refine that if better
                best_g = int(s.g[best])
                flat = s.chain(best)
                if soc_of(flat) < refiner.sum_of_costs:
                    refiner = _refiner(flat, gen, dist, rng, deadline) or refiner
            end = now + LNS_SLICE_S if stop is None else min(stop, now + LNS_SLICE_S)
            refiner.run(end, stop)
            slice_end = time.perf_counter() + LACAM_SLICE_S
            continue
        why = s.visit(budget, root_order, gen.goal, dist, pibt_arrays)
        budget = _next_budget(budget, time.perf_counter() - now)
        if why == space.GROW:
            s.grow()
        elif why == space.EMPTY:
            if first is not None:
                message = "the search space is exhausted: the plan is optimal for LaCAM*'s cost"
            break
        elif why == space.LIMIT:
            status, message = Status.TIMEOUT, f"the node limit ({max_nodes:,}) was reached"
            break
        elif why == space.FOUND:
            flat = s.chain(int(s.st[space.BEST]))
            if first is None:
                first = (time.perf_counter() - t0, soc_of(flat))
            if not anytime:
                break
            if refine and (refiner is None or soc_of(flat) < refiner.sum_of_costs):
                refiner = _refiner(flat, gen, dist, rng, deadline) or refiner
            slice_end = time.perf_counter() + LACAM_SLICE_S
            if deadline is not None:  # assembling a plan this long takes time too
                stop = deadline - FINISH_S - FINISH_S_PER_CELL * flat.size
    best = int(s.st[space.BEST])
    visits, top_on_goal, open_left = int(s.st[space.VISITS]), int(s.st[space.TOP]), s.st[space.OPEN]
    paths = None
    if best >= 0 or seed is not None:
        # The finishing step (``FINISH_S_PER_CELL``): the best plan is chosen first, and only
        # that one is converted to (x, y) paths.
        status, message = Status.SOLVED, message if not open_left else ""
        flat = s.chain(best) if best >= 0 else seed
        cost = soc_of(flat)
        if best < 0 or (seed is not None and soc_of(seed) < cost):
            flat, message, cost = seed, message or "the reversed problem's plan", soc_of(seed)
        if refiner is not None and refiner.sum_of_costs < cost:
            better = refiner.flat()
            if lns.conflict_free(better, gen.nbr, gen.goal):  # else a bug: keep LaCAM*'s plan
                flat = better
                message = (f"LNS: {refiner.kept:,} of {refiner.iterations:,} neighbourhoods "
                           "improved the plan")  # fmt: skip
        paths = kernels.xy_paths(flat, problem.grid.width)
    elif status is Status.TIMEOUT:
        message += (f"; no plan yet: at best {top_on_goal:,} of {problem.n:,} agents on their "
                    f"goals, {s.nodes:,} configurations explored")  # fmt: skip
    elapsed = time.perf_counter() - t0
    steps = 0 if paths is None else paths.shape[0] - 1
    events = [
        Event(0, "search_started", f"LaCAM*: {problem.n} labelled robots"),
        Event(steps, "finished" if paths is not None else status.value.lower(),
              f"{status}: {steps} steps, {s.nodes} configurations"
              + (f" ({message})" if message else ""),
              level="INFO" if paths is not None else "WARN"),
    ]  # fmt: skip
    result = PlanResult(status, "lacam", paths, elapsed, None, expansions=visits,
                        generated=s.nodes, message=message or "lacam",
                        events=events, distances=dist)  # fmt: skip
    if first is not None:
        result.first_solution_s, result.first_sum_of_costs = first
    return result


def warm_up() -> float:
    """Run every compiled kernel of LaCAM* once (``pibt.warm_up``, then the LNS's); seconds.

    Called when this module is imported (so before any planning clock starts): cached
    machine code loads in about 0.3 s; the first import after an install compiles for
    10-20 s on a loaded core.
    """
    t0 = time.perf_counter()
    gen, dist = pibt.warm_up()
    for cells, rows in ((np.uint16, np.uint16), (np.uint16, np.int32), (np.int32, np.uint16),
                        (np.int32, np.int32)):  # fmt: skip
        _warm_search(gen, dist.astype(rows), cells)
    flat = np.array([[0, 2], [3, 2], [4, 1], [5, 0], [2, 0]], dtype=np.int32)
    ref = lns.Refiner(flat, gen.goal, dist, gen.nbr, np.random.default_rng(0))
    ref.run(time.perf_counter() + lns.ITERATION_S + 0.01)
    lns.replan(np.array([0, 1], dtype=np.int32), ref.starts, ref.goals, ref.occ, ref.rest,
               ref.path, ref.arr, ref.dist, ref.nbr, ref.stamp, ref.mark, ref.parent, ref.hk,
               ref.hn, 100)  # fmt: skip
    ref.prioritized(np.array([1, 0]), None)
    lns.conflict_free(ref.flat(), gen.nbr, gen.goal)
    kernels.xy_paths(flat, 3)
    return time.perf_counter() - t0


def _warm_search(gen: Generator, dist: np.ndarray, dtype: type) -> None:
    """LaCAM's compiled search once to the goal, configurations stored as ``dtype`` (numba
    compiles one version per dtype of the configurations and of the distance rows)."""
    s = space.Space(gen.n, dist.shape[1], 100, 1, dtype)
    q0 = np.array([0, 2], dtype=np.int32)
    order = order_of(initial_priorities(gen, q0))
    arrays = gen.arrays()
    s.add_root(q0, order, gen.goal, dist, arrays)
    why = space.GROW
    while why in (space.GROW, space.BUDGET):
        if why == space.GROW:
            s.grow()
        why = s.visit(8, order, gen.goal, dist, arrays)
    s.chain(int(s.st[space.BEST]))


def clustered(problem: GridProblem) -> bool:
    """Whether the goals form clusters (``CLUSTERED_SHARE`` of them two steps or more inside)."""
    if problem.n == 0:
        return False
    nbr = neighbour_table(problem).astype(np.int32)
    goal = np.array([problem.index(c) for c in problem.goals], dtype=np.int32)
    return float((kernels.goal_depth(nbr, goal)[goal] >= 2).mean()) >= CLUSTERED_SHARE


def _tagged(
    progress: Callable[[dict], None] | None, t0: float, prefix: str = ""
) -> Callable[[dict], None] | None:
    """``progress`` for a phase run inside ``plan``: ``prefix`` before the phase's name, the
    seconds counted from ``t0`` (the start of ``plan``)."""
    if progress is None:
        return None

    def report(fields: dict) -> None:
        phase = f"{prefix}{fields.get('phase', '')}"
        progress({**fields, "phase": phase, "elapsed_s": time.perf_counter() - t0})

    return report


def _reversed_plan(
    problem: GridProblem, deadline: float | None, rng: np.random.Generator, alone: bool,
    progress: Callable[[dict], None] | None = None,
) -> np.ndarray | None:  # fmt: skip
    """The cheapest of ``REVERSE_TRIES`` first plans of the reversed problem (goals to starts,
    each try its own seed) read backwards, in flat cells per step.

    A plan read backwards costs about its makespan per agent (its robots arrive together),
    and the makespan varies from seed to seed (87-94 steps on one dense block): the tries
    keep the shortest. None when no plan is found in ``REVERSE_SHARE`` of the time left, or
    when its distance table would exceed ``REVERSE_MAX_BYTES`` while not ``alone`` (the
    forward table exists already; alone, ``distances`` applies its own limit).
    ``progress`` gets the reversed search's reports, phase "reversed lacam".
    """
    cells = problem.grid.width * problem.grid.height
    if not alone and problem.n * cells * 2 > REVERSE_MAX_BYTES:
        return None
    back = GridProblem(problem.grid, problem.goals, problem.starts, labelled=True)
    until = None
    if deadline is not None:
        now = time.perf_counter()
        until = now + REVERSE_SHARE * max(0.0, deadline - now)
    if progress is not None:
        progress({"phase": "reversed", "message": "distances to the start cells"})
    try:
        dist = agent_distances(back, until, progress)
    except PlanningStopped:
        return None
    best, best_cost, longest = None, 2**62, 0.0
    for _ in range(REVERSE_TRIES):
        began = time.perf_counter()
        if until is not None and began + longest > until:
            break  # another try would not end in time
        r = plan(back, deadline=until, rng=np.random.default_rng(int(rng.integers(2**63))),
                 anytime=False, dist=dist, reverse=False,
                 progress=_tagged(progress, began, "reversed "))  # fmt: skip
        longest = max(longest, time.perf_counter() - began)
        if r.paths is None:
            break
        w = problem.grid.width
        flat = np.ascontiguousarray(r.paths[::-1, :, 0] + w * r.paths[::-1, :, 1], np.int32)
        if soc_of(flat) < best_cost:
            best, best_cost = flat, soc_of(flat)
    return best


def _inside_out(
    refiner: lns.Refiner, gen: Generator, deadline: float | None,
    progress: Callable[[dict], None] | None = None,
) -> None:  # fmt: skip
    """Prioritized planning of the whole plan, the deepest goals inside their cluster first
    (then the farthest agents first), within ``PP_SHARE`` of the time left.

    The reversed plan's robots all arrive at about its makespan; planned one by one from the
    inside out, each robot arrives as soon as the ones planned before it allow (2.63 x the
    bound -> 2.0 x on a 1,000-agent dense block, in 7 rounds). ``progress``: phase
    "inside-out", every ``lns.PROGRESS_EVERY_S`` (``lns.Refiner.prioritized``).
    """
    depth = kernels.goal_depth(gen.nbr, gen.goal)[gen.goal]
    lb = gen.dist[np.arange(gen.n), refiner.starts].astype(np.int64)
    until = None
    if deadline is not None:
        now = time.perf_counter()
        until = now + PP_SHARE * max(0.0, deadline - FINISH_S - now)
    refiner.prioritized(np.lexsort((-lb, -depth)), until, progress)


def _seed_result(
    problem: GridProblem, seed: np.ndarray, first: tuple[float, int], dist: np.ndarray,
    t0: float,
) -> PlanResult:  # fmt: skip
    """The reversed problem's plan as the result (no refinement asked, or no room for it)."""
    steps = seed.shape[0] - 1
    text = "the reversed problem's plan"
    events = [Event(0, "search_started", f"LaCAM*: {problem.n} labelled robots"),
              Event(steps, "finished", f"SOLVED: {steps} steps ({text})")]  # fmt: skip
    result = PlanResult(Status.SOLVED, "lacam", kernels.xy_paths(seed, problem.grid.width),
                        time.perf_counter() - t0, None, message=text, events=events,
                        distances=dist)  # fmt: skip
    result.first_solution_s, result.first_sum_of_costs = first
    return result


def soc_of(flat: np.ndarray) -> int:
    """The sum of arrival times of a plan in flat cells per step."""
    steps = flat.shape[0] - 1
    if steps == 0:
        return 0
    moved = np.diff(flat, axis=0) != 0
    return int(np.where(moved.any(axis=0), steps - np.argmax(moved[::-1], axis=0), 0).sum())


def _refiner(
    flat: np.ndarray, gen: Generator, dist: np.ndarray, rng: np.random.Generator,
    deadline: float | None = None,
) -> lns.Refiner | None:  # fmt: skip
    """An LNS on the plan, or None when its space-time tables would take too much memory,
    or when building them (``lns.BUILD_S_PER_ENTRY``) would not end before ``deadline`` less
    the time kept to finish this plan."""
    entries = (flat.shape[0] + lns.SLACK) * gen.nbr.shape[0]
    if entries > lns.MAX_TABLE_ENTRIES:
        return None
    if deadline is not None:
        finish = FINISH_S + FINISH_S_PER_CELL * flat.size
        if time.perf_counter() + lns.BUILD_S_PER_ENTRY * entries > deadline - finish:
            return None
    return lns.Refiner(flat, gen.goal, dist, gen.nbr, rng)


def _next_budget(budget: int, took: float) -> int:
    """Node visits for the next compiled call: about ``VISIT_CALL_S`` of work each (the clock,
    progress and the LNS are looked at between calls)."""
    if took < VISIT_CALL_S / 2:
        return min(budget * 2, 1 << 16)
    if took > 2 * VISIT_CALL_S:
        return max(budget // 2, 1)
    return budget


WARM_UP_S = warm_up()
