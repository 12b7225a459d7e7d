"""The A* former's files in a run folder: per-robot statistics and the plan itself.

``robots.json`` / ``robots.csv`` hold one row per robot (its start cell, the cell it ends on,
whether that is a goal cell, the moves it makes; with several organisms the one it ends in),
as the DAM former's ``robots.*`` hold its robots'; ``plan.csv`` holds every robot's cell at
every step of the plan (map cells: x the column, y the row from the top), so a plan can be
read back without the recording. Without a plan (a time-out, an infeasible task) the robots'
rows have their start cells only and ``plan.csv`` is not written.
"""

from __future__ import annotations

import csv
import io
import json
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

from shapec.runs import atomic_write_text

if TYPE_CHECKING:
    import numpy as np

    from shapec.formers.astar.problem import GridProblem, PlanResult

ROBOT_FIELDS = ("robot", "start_x", "start_y", "end_x", "end_y", "at_goal", "moves")


def robot_rows(problem: GridProblem, result: PlanResult) -> list[dict[str, Any]]:
    """One row per robot: start, end cell (None without a plan), at a goal, moves."""
    goals = {tuple(map(int, g)) for g in problem.goals}
    rows = []
    for i, start in enumerate(problem.starts):
        row: dict[str, Any] = {"robot": i, "start_x": int(start[0]), "start_y": int(start[1]),
                               "end_x": None, "end_y": None, "at_goal": None, "moves": None}
        if result.paths is not None:
            path = result.paths[:, i]
            end = (int(path[-1][0]), int(path[-1][1]))
            moved = (path[1:] != path[:-1]).any(axis=1)
            row.update(end_x=end[0], end_y=end[1], at_goal=end in goals, moves=int(moved.sum()))
        rows.append(row)
    return rows


def _csv(rows: list[dict[str, Any]], fields: tuple[str, ...]) -> str:
    buf = io.StringIO()
    writer = csv.DictWriter(buf, fieldnames=list(fields), lineterminator="\n")
    writer.writeheader()
    writer.writerows(rows)
    return buf.getvalue()


def plan_csv(paths: np.ndarray) -> str:
    """``step,robot,x,y`` for every robot at every step of a plan (``paths[t, i]``)."""
    lines = ["step,robot,x,y"]
    for t, cells in enumerate(paths.tolist()):
        lines += [f"{t},{i},{x},{y}" for i, (x, y) in enumerate(cells)]
    return "\n".join(lines) + "\n"


def organism_column(problem: GridProblem, result: PlanResult, rows: list[dict[str, Any]],
                    parts: Sequence[tuple[str, int, int]]) -> None:  # fmt: skip
    """Several organisms: each row's ``organism``, the one whose goal cell the robot ends on
    (empty: none, or no plan)."""
    owner = {tuple(map(int, g)): name for name, lo, hi in parts for g in problem.goals[lo:hi]}
    for row in rows:
        end = (row["end_x"], row["end_y"])
        row["organism"] = owner.get(end, "") if result.paths is not None else ""


def write_outputs(problem: GridProblem, result: PlanResult, folder: Path,
                  parts: Sequence[tuple[str, int, int]] = ()) -> list[Path]:  # fmt: skip
    """Write robots.json, robots.csv and (with a plan) plan.csv into ``folder``; several
    organisms (``parts``: name and goal slice each) add each robot's ``organism``."""
    rows = robot_rows(problem, result)
    fields = ROBOT_FIELDS
    if parts:
        organism_column(problem, result, rows, parts)
        fields += ("organism",)
    files = {
        "robots.json": json.dumps(rows, indent=2) + "\n",
        "robots.csv": _csv(rows, fields),
    }
    if result.paths is not None:
        files["plan.csv"] = plan_csv(result.paths)
    written = []
    for name, text in files.items():
        atomic_write_text(folder / name, text, force=True)
        written.append(folder / name)
    return written
