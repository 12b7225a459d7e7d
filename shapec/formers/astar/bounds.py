"""Lower bounds on a grid problem's sum of costs and makespan, from true (BFS) distances.

Anonymous robots: the sum of costs is at least the minimum-sum assignment of robots to goal
cells (scipy ``linear_sum_assignment``) and the makespan at least the bottleneck assignment's
longest distance; labelled robots: the sum and the maximum of each robot's distance to its own
goal. Beyond ``EXACT_MAX_ROBOTS`` anonymous robots: each robot's distance to its nearest goal
cell (weaker, but linear). In the thesis' sequential model (one robot moves per step) the
makespan bound is the sum-of-costs bound, since every move takes a step of its own.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from shapec.formers.astar.distances import agent_distances, goal_rows
from shapec.formers.astar.problem import (
    UNREACHABLE,
    GridProblem,
    PlanningStopped,
    assignment,
    bottleneck,
    cost_matrix,
    neighbour_table,
)

#: Up to this many anonymous robots the bounds are the assignment's and the bottleneck's.
EXACT_MAX_ROBOTS = 3000
#: The assignment's seconds per cost-matrix entry: 0.07 s CPU for 1,000 x 1,000 under load
#: (``former.check_time`` keeps twice that after the planner).
ASSIGNMENT_S_PER_ENTRY = 1.5e-7


@dataclass(frozen=True)
class Bounds:
    """Sum-of-costs and makespan lower bounds (None when some goal is unreachable)."""

    soc: int | None
    makespan: int | None


def nearest_goal(problem: GridProblem) -> np.ndarray:
    """Each robot's distance to its nearest goal cell (``UNREACHABLE`` if none): one BFS from
    all goal cells at once, frontier by frontier (the N x N cost matrix it replaces took 8.5 s
    at 10,000 robots on 256 x 256 under load; this is linear in the map)."""
    nbr = neighbour_table(problem)
    d = np.full(nbr.shape[0], UNREACHABLE, dtype=np.int64)
    front = np.unique(np.array([problem.index(g) for g in problem.goals], dtype=np.int64))
    d[front] = 0
    step = 0
    while front.size:
        step += 1
        nxt = nbr[front].ravel()
        nxt = np.unique(nxt[nxt >= 0])
        nxt = nxt[d[nxt] == UNREACHABLE]
        d[nxt] = step
        front = nxt
    return d[np.array([problem.index(s) for s in problem.starts], dtype=np.int64)]


def bounds(
    problem: GridProblem, dist: np.ndarray | None = None, *, sequential: bool = False,
    makespan: int | None = None,
) -> Bounds:
    """The bounds of ``problem``; ``dist`` is ``goal_distances(problem)`` when already known,
    ``makespan`` the anonymous makespan bound (the bottleneck) when a planner computed it."""
    if problem.n == 0:
        return Bounds(0, 0)
    if not problem.labelled and problem.n > EXACT_MAX_ROBOTS:
        near = nearest_goal(problem)  # one BFS from every goal cell at once, no table
        if (near >= UNREACHABLE).any():
            return Bounds(None, None)
        soc, mk = int(near.sum()), int(near.max())
        return Bounds(soc, soc if sequential else mk)
    if dist is None:
        try:
            dist = agent_distances(problem) if problem.labelled else goal_rows(problem)
        except PlanningStopped:
            return Bounds(None, None)  # the distance table would not fit in memory
    if problem.labelled:
        # Row i is agent i's own goal (the per-agent table may be uint16: its own far value).
        starts = np.array([problem.index(s) for s in problem.starts], dtype=np.int64)
        own = dist[np.arange(problem.n), starts].astype(np.int64)
        far = np.iinfo(dist.dtype).max if dist.dtype == np.uint16 else UNREACHABLE
        if (own >= far).any():
            return Bounds(None, None)
        soc, mk = int(own.sum()), int(own.max())
    else:
        cost = cost_matrix(problem, dist)
        if cost.dtype == np.uint16:  # compact rows (many robots): their own unreachable value
            far = cost == np.iinfo(np.uint16).max
            cost = np.where(far, UNREACHABLE, cost.astype(np.int32))
        near = cost.min(axis=1)
        if (near >= UNREACHABLE).any():
            return Bounds(None, None)
        soc = assignment(cost)[0]
        mk = makespan if makespan is not None else bottleneck(cost)
    return Bounds(soc, soc if sequential else mk)
