"""LaCAM: lazy constraints addition search (Okumura, AAAI 2023) with PIBT as the generator.

A depth-first search over configurations (every robot's cell). A high-level node holds a
configuration, its PIBT priorities and a queue of low-level constraint nodes; each visit
takes the next constraint set (robots whose next cell is fixed, added lazily one robot at a
time in priority order, every neighbour and staying, shuffled with the seeded generator) and
asks PIBT (``pibt.Generator``) for a successor that meets it. A successor already seen is
pushed again rather than created, so the search leaves a livelock through the constraints the
node has not yet tried: the search is complete (it reports INFEASIBLE only after every
constraint of every node was tried) and, as long as PIBT alone makes progress, it is exactly
PIBT. The plan is the first goal configuration's chain of parents (LaCAM, not LaCAM*'s
refinement).
"""

from __future__ import annotations

import time
from collections import deque
from collections.abc import Callable

import numpy as np

from shapec.formers.astar.pibt import (
    PROGRESS_EVERY_S,
    Config,
    initial_priorities,
    next_priorities,
    order_of,
    start,
    to_paths,
)
from shapec.formers.astar.problem import (
    GridProblem,
    PlanResult,
    Status,
)
from shapec.trace import Event

#: Stop (TIMEOUT, "node limit") beyond this many configurations: each holds the robots'
#: cells, priorities and order (about 40 bytes a robot), so 1,000 robots cap memory near 4 GB.
MAX_NODES_CELLS = 100_000_000


class _Low:
    """A low-level node: robots ``who`` must go to cells ``where`` next."""

    __slots__ = ("where", "who")

    def __init__(self, who: tuple[int, ...] = (), where: tuple[int, ...] = ()) -> None:
        self.who = who
        self.where = where

    def child(self, i: int, v: int) -> _Low:
        return _Low((*self.who, i), (*self.where, v))


class _High:
    """A high-level node: a configuration, its PIBT priorities, the constraints to try."""

    __slots__ = ("order", "parent", "prio", "q", "tree")

    def __init__(self, q: Config, prio: list[float], parent: _High | None) -> None:
        self.q = q
        self.prio = prio
        self.order = order_of(prio)
        self.parent = parent
        self.tree: deque[_Low] = deque([_Low()])


def plan(
    problem: GridProblem,
    *,
    deadline: float | None = None,
    rng: np.random.Generator | None = None,
    progress: Callable[[dict], None] | None = None,
) -> PlanResult:
    """Search to a configuration with every robot on its own goal (labelled problems)."""
    t0 = time.perf_counter()
    rng = rng if rng is not None else np.random.default_rng(0)
    started = start(problem, "lacam", t0, deadline, rng)
    if isinstance(started, PlanResult):
        return started
    gen, dist = started
    q0: Config = tuple(problem.index(c) for c in problem.starts)
    goal = tuple(gen.goal)
    root = _High(q0, initial_priorities(gen, q0), None)
    explored: dict[Config, _High] = {q0: root}
    stack = [root]
    found: _High | None = None
    status, message = Status.INFEASIBLE, "every constraint of every configuration was tried"
    last = t0
    max_nodes = max(1000, MAX_NODES_CELLS // max(problem.n, 1))
    visits = 0
    while stack:
        node = stack[-1]
        if node.q == goal:
            found = node
            break
        now = time.perf_counter()
        if deadline is not None and now > deadline:
            status, message = Status.TIMEOUT, "the planning deadline passed"
            break
        if len(explored) > max_nodes:
            status, message = Status.TIMEOUT, f"the node limit ({max_nodes:,}) was reached"
            break
        if progress is not None and now - last > PROGRESS_EVERY_S:
            last = now
            at = sum(a == b for a, b in zip(node.q, goal, strict=True))
            progress({"phase": "lacam", "nodes": len(explored), "visits": visits,
                      "at_goal": at, "elapsed_s": now - t0})  # fmt: skip
        if not node.tree:
            stack.pop()
            continue
        visits += 1
        low = node.tree.popleft()
        depth = len(low.who)
        if depth < problem.n:
            i = node.order[depth]
            cands = list(gen.cands[node.q[i]])
            for k in rng.permutation(len(cands)).tolist():
                node.tree.append(low.child(i, cands[k]))
        q = gen.step(node.q, node.order, tuple(zip(low.who, low.where, strict=True)))
        if q is None:
            continue
        known = explored.get(q)
        if known is not None:
            stack.append(known)
            continue
        new = _High(q, next_priorities(gen, node.prio, q), node)
        explored[q] = new
        stack.append(new)
    elapsed = time.perf_counter() - t0
    paths = None
    if found is not None:
        status, message = Status.SOLVED, ""
        chain = []
        at: _High | None = found
        while at is not None:
            chain.append(at.q)
            at = at.parent
        paths = to_paths(problem, chain[::-1])
    steps = 0 if paths is None else paths.shape[0] - 1
    events = [
        Event(0, "search_started", f"LaCAM: {problem.n} labelled robots"),
        Event(steps, "finished" if paths is not None else status.value.lower(),
              f"{status}: {steps} steps, {len(explored)} configurations"
              + (f" ({message})" if message else ""),
              level="INFO" if paths is not None else "WARN"),
    ]  # fmt: skip
    return PlanResult(status, "lacam", paths, elapsed, None, expansions=visits,
                      generated=len(explored), message=message or "lacam",
                      events=events, distances=dist)  # fmt: skip
