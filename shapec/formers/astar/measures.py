"""Plan statistics, computed from the paths alone (so any planner's plan is measured alike).

- ``moves``: unit moves of all robots; ``cost`` = 0.2 x moves (the thesis' price).
- ``steps``: time steps of the plan (``paths`` has steps + 1 rows).
- ``makespan``: the last step at which some robot moves.
- ``sum_of_costs``: sum over robots of the step after which it never moves again (MAPF's sum
  of arrival times; waits before arrival count). In a *sequential* plan (the joint thesis
  model, one robot per step) time is not shared, so there a robot's cost is its own moves and
  ``sum_of_costs`` = ``makespan`` = ``moves``.
- ``lower_bound_soc``, ``lower_bound_makespan``: ``bounds.bounds`` (true distances; assignment
  and bottleneck for anonymous robots, each robot's own distance for labelled ones).
- ``max_robot_travel``: the most moves one robot makes; ``robots_never_moved``.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from shapec.formers.astar.bounds import bounds
from shapec.formers.astar.problem import (
    STEP_COST,
    GridProblem,
    PlanResult,
)


def path_stats(paths: np.ndarray, *, sequential: bool) -> dict[str, int | float]:
    """Moves, steps, makespan, sum of costs, longest travel, robots that never moved."""
    p = np.asarray(paths, dtype=np.int64)
    steps = p.shape[0] - 1
    if steps == 0:
        moved = np.zeros((0, p.shape[1]), dtype=bool)
    else:
        moved = (np.diff(p, axis=0) != 0).any(axis=2)  # (steps, N)
    per_robot = moved.sum(axis=0)
    moves = int(per_robot.sum())
    any_move = np.nonzero(moved.any(axis=1))[0]
    makespan = int(any_move[-1]) + 1 if any_move.size else 0
    if sequential:
        soc = moves
        makespan = moves
    elif steps == 0:
        soc = 0
    else:
        # Arrival = 1 + the last step index at which the robot moved (0 if it never did).
        last = np.where(moved.any(axis=0), steps - np.argmax(moved[::-1], axis=0), 0)
        soc = int(last.sum())
    return {
        "moves": moves,
        "cost": round(STEP_COST * moves, 10),
        "steps": steps,
        "makespan": makespan,
        "sum_of_costs": soc,
        "max_robot_travel": int(per_robot.max()) if per_robot.size else 0,
        "robots_never_moved": int((per_robot == 0).sum()),
    }


def bounds_stats(
    problem: GridProblem, *, sequential: bool, dist: np.ndarray | None = None,
    makespan: int | None = None,
) -> dict[str, int | None]:
    """The two lower bounds on true grid distances (see the module docstring); ``makespan``:
    the planner's own makespan bound, when it computed one."""
    b = bounds(problem, dist, sequential=sequential, makespan=makespan)
    return {"lower_bound_soc": b.soc, "lower_bound_makespan": b.makespan}


def plan_stats(problem: GridProblem, result: PlanResult) -> dict[str, Any]:
    """Every statistic of a result; plan-dependent ones are None when there is no plan."""
    out: dict[str, Any] = {
        "status": result.status.value,
        "planner": result.planner,
        "heuristic": result.heuristic,
        "robots": problem.n,
        "expansions": result.expansions,
        "generated": result.generated,
        "plan_time_s": round(result.plan_time_s, 6),
    }
    if result.first_solution_s is not None:  # anytime planners: the first plan, then the best
        out["first_solution_s"] = round(result.first_solution_s, 6)
        out["first_sum_of_costs"] = result.first_sum_of_costs
    if result.paths is not None:
        out.update(path_stats(result.paths, sequential=result.sequential))
    else:
        keys = ("moves", "cost", "steps", "makespan", "sum_of_costs", "max_robot_travel",
                "robots_never_moved")  # fmt: skip
        out.update(dict.fromkeys(keys))
    if result.status.value not in ("INFEASIBLE", "INVALID_START"):
        stopped_early = result.status.value == "TIMEOUT" and result.expansions == 0
        if result.distances is None and result.paths is None and stopped_early:
            # The deadline passed in the planner's precomputation: computing the distances
            # now would keep the caller waiting well past its deadline.
            out.update({"lower_bound_soc": None, "lower_bound_makespan": None})
        else:
            out.update(bounds_stats(problem, sequential=result.sequential,
                                    dist=result.distances,
                                    makespan=result.makespan_bound))  # fmt: skip
    else:
        out.update({"lower_bound_soc": None, "lower_bound_makespan": None})
    return out
