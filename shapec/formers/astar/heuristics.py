"""Heuristics of the joint A*: the thesis' nine (section 3.2) and the new default ``assignment``.

All return distances in cells (the planner scales by the step cost 0.2, so g and h share
one unit; the thesis' pseudocode added raw cell distances to g counted in 0.2 steps, i.e. a
weight of 5 on h, which ``joint.plan(weight=5)`` reproduces). Robots are interchangeable, so
the thesis' heuristics score each robot against its *nearest* goal cell, except where the
thesis says otherwise:

=====================  ==========================================================  =========
name                   h(state), r = robot cells, G = goal cells                   admissible
=====================  ==========================================================  =========
euclid                 sum_r min_g |r - g|_2                                       yes
euclid2                sum_r min_g |r - g|_2^2 (the thesis' greedy over-estimate)  no
manhattan              sum_r min_g |r - g|_1                                       yes
manhattan-tiebreak     manhattan * (1 + p), p = 1 / (expected longest plan)        no (tie)
dijkstra               0                                                           yes
euklid_sum             sum_r sum_g |r - g|_2                        (eq. 3.10)     no
euklid_avg             euklid_sum / n                               (eq. 3.11)     no
euklid_max             sum_r max_g |r - g|_2                        (eq. 3.13)     no
euklid_w               euclid + W for each robot not on a goal cell (eq. 3.14)     no
assignment             min-cost matching of robots to goal cells on true grid      yes,
                       distances (BFS around obstacles; scipy linear_sum_assignment) consistent
=====================  ==========================================================  =========

``euklid_w``: the thesis adds "to specific robots a constant, which decreases their
probability of moving"; we read this as a constant W = 1 cell on every robot that is not yet on
a goal cell, so a move that takes a robot off a goal cell costs W more and settled robots
tend to stay. Every heuristic but ``assignment`` is a sum of per-cell values, so the planner
updates it in O(1) per move (``table``); ``assignment`` is computed per state.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.optimize import linear_sum_assignment

from shapec.formers.astar.options import HEURISTICS
from shapec.formers.astar.problem import (
    MAX_DISTANCE_ENTRIES,
    UNREACHABLE,
    GridProblem,
    PlanningStopped,
    Status,
    goal_distances,
)

#: The heuristics implemented here, in the order the CLI lists them (declared with the options).
NAMES: tuple[str, ...] = HEURISTICS
#: Heuristics that never over-estimate and are consistent: A* with them is optimal.
ADMISSIBLE = frozenset({"assignment", "euclid", "manhattan", "dijkstra"})
#: euklid_w's constant per robot off the goal cluster, in cells.
EUKLID_W = 1.0


def default_weight(name: str) -> float:
    """The weight on h in f = g + w h, both in cells: the thesis' for its heuristics, 1 for ours."""
    return 1.0 if name == "assignment" else THESIS_WEIGHT


#: The thesis' cost units: g counts 0.2 a move, h raw cell distances (its pseudocode), which
#: in cells is f = g + 5 h.
THESIS_WEIGHT = 5.0


@dataclass
class Heuristic:
    """A heuristic bound to one problem: ``table[cell]`` (separable) or ``of_state``."""

    name: str
    table: np.ndarray | None  # per flat cell, when h is a sum over robots
    dist: np.ndarray | None = None  # (goals, cells) true distances, for assignment

    def of_state(self, state: tuple[int, ...]) -> float:
        if self.table is not None:
            return float(self.table[list(state)].sum())
        assert self.dist is not None
        cost = self.dist[:, state]
        rows, cols = linear_sum_assignment(cost)
        return float(cost[rows, cols].sum())


def _cell_goal_offsets(problem: GridProblem) -> tuple[np.ndarray, np.ndarray]:
    """dx, dy from every cell (flat) to every goal: shapes (cells, goals)."""
    w, h = problem.grid.width, problem.grid.height
    ys, xs = np.divmod(np.arange(w * h), w)
    gx = np.array([g[0] for g in problem.goals], dtype=np.float64)
    gy = np.array([g[1] for g in problem.goals], dtype=np.float64)
    return xs[:, None] - gx[None, :], ys[:, None] - gy[None, :]


def make(name: str, problem: GridProblem, deadline: float | None = None) -> Heuristic:
    """The heuristic ``name`` for ``problem``; ValueError for an unknown name.

    PlanningStopped when the tables would not fit in memory or ``deadline`` passes.
    """
    if name not in NAMES:
        raise ValueError(f"unknown heuristic {name!r}; choose one of {', '.join(NAMES)}")
    if name == "assignment":
        return Heuristic(name, None, goal_distances(problem, deadline))
    ncells = problem.grid.width * problem.grid.height
    if name != "dijkstra" and ncells * problem.n > MAX_DISTANCE_ENTRIES // 2:  # float64 tables
        raise PlanningStopped(Status.FAILED, (
            f"the {name} table ({problem.n:,} goal cells x {ncells:,} map cells) would not fit "
            "in memory: give a smaller map (--map)"
        ))  # fmt: skip
    if name == "dijkstra":
        return Heuristic(name, np.zeros(ncells))
    dx, dy = _cell_goal_offsets(problem)
    e = np.hypot(dx, dy)
    if name == "euclid":
        table = e.min(axis=1)
    elif name == "euclid2":
        table = (dx**2 + dy**2).min(axis=1)
    elif name in ("manhattan", "manhattan-tiebreak"):
        table = (np.abs(dx) + np.abs(dy)).min(axis=1)
        if name == "manhattan-tiebreak":
            # Eq. 2.2-2.3: p = min step cost / expected maximum path length; we expect no
            # plan longer than every robot crossing the map once.
            longest = problem.n * (problem.grid.width + problem.grid.height)
            table = table * (1.0 + 1.0 / longest)
    elif name == "euklid_sum":
        table = e.sum(axis=1)
    elif name == "euklid_avg":
        table = e.sum(axis=1) / problem.n
    elif name == "euklid_max":
        table = e.max(axis=1)
    else:  # euklid_w
        table = e.min(axis=1) + np.where(e.min(axis=1) > 0, EUKLID_W, 0.0)
    return Heuristic(name, table.astype(np.float64))


def unreachable(h: Heuristic, state: tuple[int, ...]) -> bool:
    """True when some robot of ``state`` cannot reach any goal (assignment only)."""
    return h.dist is not None and bool((h.dist[:, state].min(axis=0) >= UNREACHABLE).any())
