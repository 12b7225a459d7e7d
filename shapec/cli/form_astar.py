"""``shapec form FILE --algo astar``: build the grid problem, plan, validate, report, record.

Coordinates in the output (layouts, ``final_cells``, ``paths``) are map cells: x = column,
y = row from the top (``shapec.maps``); the organism is placed upright (its +y is up the
page). Exit codes: 0 a valid plan; 1 bad input or an infeasible problem (message on
stderr; with ``--json`` the JSON object is printed too); 3 no plan (TIMEOUT / FAILED), the
statistics so far printed; 4 a plan that failed the independent validator (a bug).
"""

from __future__ import annotations

import json
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import typer

from shapec.cli.form import FormOptions
from shapec.compiler.goal import ROTATIONS, goal_cluster
from shapec.errors import InfeasibleError, OptionError
from shapec.formers.astar import heuristics, joint, scalable
from shapec.formers.astar.draw import LEGEND, draw, window
from shapec.formers.astar.measures import plan_stats
from shapec.formers.astar.problem import (
    GridProblem,
    PlanResult,
    Status,
    default_arena,
    line_starts,
    place_goal,
    random_starts,
)
from shapec.formers.astar.validate import validate_plan
from shapec.maps import GridMap, check_scen_fits, read_map, read_scen
from shapec.runs import check_target
from shapec.trace import RunInfo

PLANNERS = ("joint", "scalable")
STARTS = ("vertical", "horizontal", "random")
#: Planning time limit when --timeout is not given (the thesis' five minutes).
DEFAULT_TIMEOUT_S = 300.0
EXIT_NO_PLAN, EXIT_INVALID = 3, 4


@dataclass
class Outcome:
    """A finished plan with its verdict and statistics, ready to print and record."""

    problem: GridProblem
    result: PlanResult
    summary: dict[str, Any]


def parse_cell(option: str, text: str) -> tuple[int, int]:
    parts = text.split(",")
    try:
        x, y = (int(p) for p in parts)
    except ValueError:
        raise OptionError(option, f"expected X,Y (two integers), got {text!r}") from None
    return x, y


def solve(
    problem: GridProblem, planner: str, heuristic: str, timeout: float | None, seed: int
) -> Outcome:
    """Run a planner, then the independent validator, and gather every statistic."""
    if planner not in PLANNERS:
        raise OptionError("--planner", f"unknown planner {planner!r}; choose joint or scalable")
    if planner == "joint" and heuristic not in heuristics.NAMES:
        raise OptionError(
            "--heuristic", f"unknown heuristic {heuristic!r}; choose {', '.join(heuristics.NAMES)}"
        )
    if timeout is not None and not timeout > 0:  # NaN too: it would never run out
        raise OptionError("--timeout", "must be a positive number of seconds")
    limit = DEFAULT_TIMEOUT_S if timeout is None else timeout
    deadline = time.perf_counter() + limit
    rng = np.random.default_rng(seed)
    if planner == "joint":
        result = joint.plan(problem, heuristic=heuristic, deadline=deadline, rng=rng)
    else:
        result = scalable.plan(problem, deadline=deadline, rng=rng)
    summary = plan_stats(problem, result)
    if result.paths is not None:
        verdict = validate_plan(
            problem.grid, problem.starts, problem.goals, result.paths,
            sequential=result.sequential,
        )  # fmt: skip
        summary["valid"] = verdict.ok
        summary["validation_errors"] = verdict.errors
        summary["final_cells"] = [[int(x), int(y)] for x, y in result.paths[-1]]
    else:
        summary["valid"] = False
        summary["final_cells"] = None
    summary["message"] = result.message
    if planner == "joint" and result.status is Status.TIMEOUT and problem.n > 12:
        summary["message"] += "; the joint state space grows exponentially: try --planner scalable"
    return Outcome(problem, result, summary)


def exit_code(outcome: Outcome) -> int:
    status = outcome.result.status
    if status.solved:
        return 0 if outcome.summary["valid"] else EXIT_INVALID
    return EXIT_NO_PLAN


def json_object(outcome: Outcome, with_paths: bool, extra: dict[str, Any]) -> dict[str, Any]:
    obj = dict(outcome.summary)
    obj.update(extra)
    if with_paths:
        paths = outcome.result.paths
        obj["paths"] = None if paths is None else np.transpose(paths, (1, 0, 2)).tolist()
    return obj


STAT_LINES = (
    ("total cost (0.2 per move)", "cost"),
    ("expansions", "expansions"),
    ("moves (travel)", "moves"),
    ("longest single-robot travel", "max_robot_travel"),
    ("robots that never moved", "robots_never_moved"),
    ("number of steps", "steps"),
    ("makespan (bound)", "makespan"),
    ("sum of costs (bound)", "sum_of_costs"),
    ("planning time [s]", "plan_time_s"),
)


def text_report(outcome: Outcome, show_steps: bool, title: str) -> str:
    """The thesis' output: start and end layouts, the steps, then the statistics."""
    p, r, s = outcome.problem, outcome.result, outcome.summary
    cells = list(p.starts) + list(p.goals)
    box = window(cells, p.grid)
    out = [title, "", "start layout:", draw(p.grid, p.starts, p.goals, box=box)]
    if r.paths is not None:
        final = [tuple(c) for c in r.paths[-1].tolist()]
        out += ["", "end layout:", draw(p.grid, final, p.goals, box=box)]
        out += ["", f"steps ({LEGEND}):" if show_steps else "steps:"]
        out += _steps(p, r.paths, show_steps, box)
    out.append("")
    out.append(f"status: {s['status']}" + (f" ({s['message']})" if s.get("message") else ""))
    for label, key in STAT_LINES:
        value = s.get(key)
        if value is None:
            continue
        if key == "makespan":
            value = f"{value} ({s['lower_bound_makespan']})"
        elif key == "sum_of_costs":
            value = f"{value} ({s['lower_bound_soc']})"
        out.append(f"{label}: {value}")
    if r.paths is None:
        if s.get("lower_bound_soc") is not None:
            out.append(f"lower bounds: sum of costs {s['lower_bound_soc']}, makespan "
                       f"{s['lower_bound_makespan']}")  # fmt: skip
        out.append("valid: - (no plan)")
    else:
        out.append(f"valid: {'yes' if s['valid'] else 'NO'}")
    for err in s.get("validation_errors", []):
        out.append(f"  validator: {err}")
    return "\n".join(out)


def _steps(p: GridProblem, paths: np.ndarray, show: bool, box: tuple[int, int, int, int]) -> list:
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


def record(outcome: Outcome, info: RunInfo, out: Path, force: bool) -> Path:
    """Write the recording through the recorder (the only place that imports rerun)."""
    from shapec.record import record_run

    return record_run(outcome.result.trace(outcome.problem), info, out, force=force)


# -- shapec form --algo astar ------------------------------------------------------------


def _starts(opts: FormOptions, n: int, grid: GridMap, at: tuple[int, int], planner: str) -> list:
    given = [
        o for o, v in (("--start", opts.start), ("--starts", opts.starts_file),
                       ("--from", opts.from_file)) if v is not None
    ]  # fmt: skip
    if len(given) > 1:
        raise OptionError(given[1], f"give only one of --start, --starts, --from (got {given})")
    if opts.starts_file is not None:
        entries = read_scen(opts.starts_file)
        if len(entries) < n:
            raise OptionError("--starts", f"{opts.starts_file} has {len(entries)} starts, need {n}")
        check_scen_fits(entries[:n], grid, opts.starts_file)
        return [e.start for e in entries[:n]]
    kind = opts.start or ("horizontal" if planner == "joint" else "random")
    if kind not in STARTS:
        raise OptionError("--start", f"unknown start {kind!r}; choose {', '.join(STARTS)}")
    if kind == "random":
        return random_starts(n, grid, np.random.default_rng(opts.rng_seed))
    return line_starts(kind, n, grid, at)


def build_problem(opts: FormOptions) -> tuple[GridProblem, str]:
    """The grid problem of a ``form`` invocation and the organism's name."""
    from shapec.compiler.load import compile_file

    if opts.rotate not in ROTATIONS:
        raise OptionError("--rotate", f"must be one of 0, 90, 180, 270, got {opts.rotate}")
    org = compile_file(opts.file)
    cluster = goal_cluster(org)
    from_cluster = None
    if opts.from_file is not None:
        from_cluster = goal_cluster(compile_file(opts.from_file))
    n = opts.robots if opts.robots is not None else len(cluster)
    if n <= 0:
        raise OptionError("--robots", "must be a positive number of robots for the A* former")
    if n < len(cluster):
        raise InfeasibleError(
            f"error: too few robots: {n} robots for an organism of {len(cluster)} modules"
        )
    if n > len(cluster):
        raise OptionError(
            "--robots", f"{n} robots for {len(cluster)} goal cells: the A* formers need one "
            "robot per module (leave --robots out)"
        )  # fmt: skip
    if from_cluster is not None and len(from_cluster) != n:
        raise InfeasibleError(
            f"error: --from {opts.from_file} has {len(from_cluster)} modules, the goal has {n}: "
            "reconfiguration needs the same number of robots"
        )
    if opts.map_file is not None:
        grid = read_map(opts.map_file)
    else:
        extent = max(max(abs(x), abs(y)) for x, y in cluster + (from_cluster or [(0, 0)]))
        grid = default_arena(n, 2 * extent + 1, opts.start in ("vertical", "horizontal")
                             or (opts.start is None and opts.planner == "joint"))  # fmt: skip
    at = parse_cell("--at", opts.at) if opts.at else grid.centre()
    if not grid.inside(at):
        raise OptionError("--at", f"{at} is off the {grid.width}x{grid.height} map")
    goals = place_goal(cluster, at, opts.rotate)
    if from_cluster is not None:
        starts = place_goal(from_cluster, at, 0)
    else:
        starts = _starts(opts, n, grid, at, opts.planner)
    return GridProblem(grid, tuple(starts), tuple(goals)), org.name


def run(opts: FormOptions) -> int:
    """Entry point of ``shapec form --algo astar``; returns the exit code."""
    if opts.record is not None and not opts.no_record:  # before planning, not after
        check_target(opts.record, opts.force, "recording file")
    problem, name = build_problem(opts)
    outcome = solve(problem, opts.planner, opts.heuristic, opts.timeout, opts.rng_seed)
    status = outcome.result.status
    config = {
        "file": str(opts.file), "planner": opts.planner,
        "heuristic": opts.heuristic if opts.planner == "joint" else None,
        "robots": problem.n, "map": str(opts.map_file) if opts.map_file else None,
        "width": problem.grid.width, "height": problem.grid.height,
        "at": opts.at, "rotate": opts.rotate, "start": opts.start,
        "starts": str(opts.starts_file) if opts.starts_file else None,
        "from": str(opts.from_file) if opts.from_file else None,
        "timeout": opts.timeout, "seed": opts.rng_seed,
    }  # fmt: skip
    extra: dict[str, Any] = {"organism": name, "seed": opts.rng_seed}
    if opts.execute and outcome.result.paths is not None:
        from shapec.experiments.execute import execute_summary  # the plan in the pymunk world

        extra.update(execute_summary(outcome))
    if status not in (Status.INFEASIBLE, Status.INVALID_START) and not opts.no_record:
        extra["recording"] = str(_record(opts, outcome, name, config))
    if opts.json:
        typer.echo(json.dumps(json_object(outcome, opts.paths, extra)))
    else:
        title = f"A* ({opts.planner}) forming {name} with {problem.n} robots"
        if opts.planner == "joint":
            title += f", heuristic {opts.heuristic}"
        typer.echo(text_report(outcome, opts.show_steps, title))
        for key in (k for k in extra if k.startswith("executed_")):
            typer.echo(f"{key}: {extra[key]}")
        if "recording" in extra:
            typer.echo(f"recording: {extra['recording']}")
    if status in (Status.INFEASIBLE, Status.INVALID_START):
        raise InfeasibleError(f"error: {status}: {outcome.result.message}")
    return exit_code(outcome)


def _record(opts: FormOptions, outcome: Outcome, name: str, config: dict) -> Path:
    info = RunInfo(
        algo="astar", organism=name, seed=opts.rng_seed, config=config,
        statistics={k: v for k, v in outcome.summary.items() if k != "final_cells"},
    )  # fmt: skip
    if opts.record is not None:
        return record(outcome, info, opts.record, opts.force)
    from shapec.runs import atomic_write_text, new_run_dir, slug

    # The same layout as a DAM run's folder: runs/<shape>-astar-s<seed>/{summary.json,<shape>.rrd}
    folder = new_run_dir(opts.out_dir, f"{name}-astar-s{opts.rng_seed}")
    atomic_write_text(folder / "summary.json", json.dumps(outcome.summary, indent=1) + "\n")
    return record(outcome, info, folder / f"{slug(name)}.rrd", opts.force)
