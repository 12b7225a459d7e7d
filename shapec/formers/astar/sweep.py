"""The A* problem of a sweep run (``FormerPlugin.sweep_prepare``): as ``shapec form`` builds
it, or with the sweep-only keys ``arena`` (an empty square map of that side), ``from_at``
(where the ``from`` organism stands) and ``dam_starts`` (the DAM run's start layout with the
same seed, handed in by the sweep as ``layout``)."""

from __future__ import annotations

import dataclasses
import math
from typing import TYPE_CHECKING, Any

from shapec.errors import OptionError
from shapec.formers.astar.former import (
    AstarProblem,
    clusters_apart,
    grid_problem,
    parse_cell,
    run_config,
)
from shapec.lattice import flip_row

if TYPE_CHECKING:
    import numpy as np

    from shapec.formers.astar.options import AstarOptions
    from shapec.formers.base import FormTask
    from shapec.lattice import Cell


def sweep_problem(
    task: FormTask, options: AstarOptions, extras: dict[str, Any], rng: np.random.Generator,
    layout: dict[str, Any] | None = None,
) -> AstarProblem:  # fmt: skip
    """The A* problem of a sweep run (``layout``: the DAM's, when ``dam_starts`` is set)."""
    from shapec.compiler.goal import goal_cluster
    from shapec.maps import GridMap

    config = {**run_config(task, options), **extras}
    if task.extra:  # a group: the goal clusters apart, planned together, as shapec form does
        return _group_problem(task, options, extras, rng, config)
    cluster = list(goal_cluster(task.organism))
    if extras.get("dam_starts"):
        if layout is None:
            raise OptionError("dam_starts", "needs the DAM former's start layout")
        problem, frame = layout_problem(layout, cluster)
        return AstarProblem(problem, task.organism.name, task.seed, config, frame)
    src = list(goal_cluster(task.source)) if task.source is not None else None
    if src is not None and len(src) > len(cluster):
        src = src[: len(cluster)]  # a cut target reconfigures from the same number of modules
    if "arena" in extras:
        side = int(extras["arena"])
        task = dataclasses.replace(task, grid=GridMap.empty(side, side))
    src_at = parse_cell("from_at", str(extras["from_at"])) if "from_at" in extras else None
    problem = grid_problem(task, options, cluster, rng, src, src_at=src_at)
    return AstarProblem(problem, task.organism.name, task.seed, config)


def _group_problem(
    task: FormTask, options: AstarOptions, extras: dict[str, Any], rng: np.random.Generator,
    config: dict[str, Any],
) -> AstarProblem:  # fmt: skip
    """Several organisms in a sweep run: ``clusters_apart`` on the map (``arena``: an empty
    square one); ``dam_starts`` and ``from`` start one organism and are refused."""
    from shapec.maps import GridMap

    for key in ("dam_starts", "from_at"):
        if extras.get(key):
            raise OptionError(key, "starts one organism; a group's runs leave it out")
    if task.source is not None:
        raise OptionError("from", "reconfigures one organism, not a group")
    if "arena" in extras:
        side = int(extras["arena"])
        task = dataclasses.replace(task, grid=GridMap.empty(side, side))
    cluster, parts = clusters_apart(task.organisms)
    problem = grid_problem(task, options, cluster, rng)
    name = "+".join(o.name for o in task.organisms)
    return AstarProblem(problem, name, task.seed, config, parts=tuple(parts))


def layout_problem(layout: dict[str, Any], cluster: list[Cell]) -> tuple[Any, dict[str, Any]]:
    """The A* problem of a DAM start layout: its arena, its seed place, and the start poses of
    the robots nearest the seed (the seed robot first), snapped to the grid aligned with the
    DAM's lattice, and the frame to execute the plan in that arena. A* uses one robot per
    module; the rest stay away."""
    from shapec.formers.astar.problem import GridProblem, place_goal
    from shapec.maps import GridMap

    (width, height), (sx, sy, _), poses = layout["arena"], layout["seed_pose"], layout["poses"]
    ox, oy = (sx - 0.5) % 1.0, (sy - 0.5) % 1.0
    gw, gh = int(width - ox), int(height - oy)

    def cell(x: float, y: float) -> Cell:
        return math.floor(x - ox), flip_row(math.floor(y - oy), gh)

    order = [0, *sorted(range(1, len(poses)),
                        key=lambda i: math.hypot(poses[i, 0] - sx, poses[i, 1] - sy))]  # fmt: skip
    starts: list[Cell] = []
    chosen: list[int] = []
    for i in order:
        c = cell(poses[i, 0], poses[i, 1])
        if c not in starts and len(starts) < len(cluster):
            starts.append(c)
            chosen.append(i)
    if len(starts) < len(cluster):
        raise OptionError("dam_starts", "the DAM run has too few robots for the A* problem")
    goals = place_goal(cluster, cell(sx, sy), 0)
    problem = GridProblem(GridMap.empty(gw, gh), tuple(starts), tuple(goals))
    frame = {
        "origin": (ox, oy), "arena": (width, height), "headings": poses[chosen, 2].copy(),
    }  # fmt: skip
    return problem, frame
