"""The human report of an A* run: start and end layouts, the steps, then the statistics.

Coordinates are map cells, x = column and y = row from the top (as MovingAI files count them).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from shapec.formers.astar.draw import LEGEND, draw, window

if TYPE_CHECKING:
    from shapec.formers.astar.options import AstarOptions
    from shapec.formers.astar.problem import GridProblem
    from shapec.formers.base import FormResult

STAT_LINES = (
    ("total cost (0.2 per move)", "cost"),
    ("expansions", "expansions"),
    ("moves (travel: cell moves of all robots)", "moves"),
    ("longest single-robot travel", "max_robot_travel"),
    ("robots that never moved", "robots_never_moved"),
    ("number of steps", "steps"),
    ("makespan (lower bound)", "makespan"),
    ("sum of costs (lower bound)", "sum_of_costs"),
    ("planning time [s]", "plan_time_s"),
    ("first plan found at [s]", "first_solution_s"),
    ("first plan's sum of costs", "first_sum_of_costs"),
)
#: What the makespan and sum-of-costs lines mean (measures.py defines them).
MEANING = (
    "note: makespan = the step of the last move; sum of costs = per robot the step after which "
    "it never moves again, summed (waits count); (in brackets) lower bounds from true distances"
)
SEQUENTIAL = "note: one robot moves per step here, so makespan = sum of costs = moves"


def title(result: FormResult, options: AstarOptions) -> str:
    s = result.statistics
    text = f"A* ({options.planner}) forming {s['organism']} with {s['robots']} robots"
    if options.planner == "joint":
        text += f", heuristic {options.heuristic}"
    return text


def text_report(result: FormResult, options: AstarOptions) -> str:
    """Layouts, steps and statistics of a finished A* run."""
    outcome, s = result.native, result.statistics
    p, r = outcome.problem, outcome.result
    box = window(list(p.starts) + list(p.goals), p.grid)
    out = [title(result, options), "", f"legend: {LEGEND}",
           "cells: (x, y) = (map column, map row from the top, as MovingAI counts, in the "
           "text, --json and shapec render; shapec compile's y counts up)",
           _crop_line(p.grid, box), "",
           "start layout:", draw(p.grid, p.starts, p.goals, box=box)]  # fmt: skip
    if r.paths is not None:
        final = [tuple(c) for c in r.paths[-1].tolist()]
        out += ["", "end layout:", draw(p.grid, final, p.goals, box=box)]
        if not s.get("scen"):  # an organism's goal cells are its modules; a scenario's are not
            out += _modules_line(final, p.goals)
        out += ["", "steps:"]
        out += _steps(p, r.paths, options.show_steps, box)
    out.append("")
    message = f" ({s['message']})" if s.get("message") else ""
    out.append(f"status: {s['status']} [{s['detail']}]{message}")
    out += organism_lines(s)
    out += _stat_lines(s)
    if s.get("makespan") is not None:
        sequential = r.paths is not None and getattr(r, "sequential", False)
        out += [MEANING] + ([SEQUENTIAL] if sequential else [])
    executed = s.get("executed_status")
    if r.paths is None:
        out.append("valid: - (no plan)")
    elif executed is not None and executed != "formed":
        # The plan passed the validator, but the robots did not form it: never "yes".
        out.append(f"valid: NO (the plan is valid; its execution ended {executed})")
    else:
        out.append(f"valid: {'yes' if result.verdict.valid else 'NO'}")
    out += [f"  validator: {err}" for err in result.verdict.problems]
    out += [f"{key}: {s[key]}" for key in s if key.startswith("executed_")]
    return "\n".join(out)


#: Robot-to-module lines are printed up to this many robots.
MODULES_LINE_MAX = 40


def _modules_line(final: list[tuple[int, int]], goals: tuple) -> list[str]:
    """Which module (``shapec show``'s id: goal cell k is module k) each robot ended on."""
    if len(final) > MODULES_LINE_MAX:
        return []
    index = {tuple(g): k for k, g in enumerate(goals)}
    pairs = [f"robot {i} m{index[c]}" for i, c in enumerate(final) if c in index]
    return ["robots on modules (m = shapec show's module id): " + ", ".join(pairs)] if pairs else []


def organism_lines(s: dict) -> list[str]:
    """Several organisms: one line each (name, goal cells held at the end of the modules, and
    the step from which it stays formed)."""
    lines = []
    for o in s.get("organisms") or ():
        since = o.get("time_formed_steps")
        when = f" from step {since}" if o["status"] == "formed" and since is not None else ""
        lines.append(f"  {o['name']}: {o['status']}{when}, {o['modules_docked']} of "
                     f"{o['modules']} modules on their goal cells")  # fmt: skip
    return ["organisms:", *lines] if lines else []


def _crop_line(grid: object, box: tuple[int, int, int, int]) -> str:
    """Which part of the map the layouts show (the step lines use whole-map cells)."""
    x0, y0, x1, y1 = box
    w, h = getattr(grid, "width", 0), getattr(grid, "height", 0)
    if (x0, y0, x1, y1) == (0, 0, w - 1, h - 1):
        return f"layouts: the whole {w} x {h} map"
    return (f"layouts: columns {x0}-{x1}, rows {y0}-{y1} of the {w} x {h} map (the top-left "
            f"character is cell ({x0}, {y0}))")  # fmt: skip


def _stat_lines(s: dict) -> list[str]:
    out = []
    for label, key in STAT_LINES:
        value = s.get(key)
        if value is None:
            continue
        if key == "makespan":
            value = f"{value} ({s['lower_bound_makespan']})"
        elif key == "sum_of_costs":
            value = f"{value} ({s['lower_bound_soc']})"
        out.append(f"{label}: {value}")
    if s.get("moves") is None and s.get("lower_bound_soc") is not None:
        out.append(f"lower bounds: sum of costs {s['lower_bound_soc']}, makespan "
                   f"{s['lower_bound_makespan']}")  # fmt: skip
    return out


def _steps(
    p: GridProblem, paths: np.ndarray, show: bool, box: tuple[int, int, int, int]
) -> list[str]:
    lines = []
    for t in range(1, paths.shape[0]):
        moving = np.nonzero((paths[t] != paths[t - 1]).any(axis=1))[0]
        if len(moving) <= 3:
            what = ", ".join(
                f"robot {i} {tuple(paths[t - 1, i].tolist())} -> {tuple(paths[t, i].tolist())}"
                for i in moving
            )
        else:
            what = f"{len(moving)} robots move"
        lines.append(f"step {t}: {what or 'all wait'}")
        if show:
            now = [tuple(c) for c in paths[t].tolist()]
            moved = [tuple(paths[t, i].tolist()) for i in moving]
            lines.append(draw(p.grid, now, p.goals, moved, box=box))
    return lines
