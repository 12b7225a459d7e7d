"""Run functions of the registered algorithms: one sweep run of a former -> its statistics.

They call the formers' library code the way ``shapec form`` does (same configuration
building, validator and recorder), without printing. Imported only inside worker processes.
A spec's ``modules`` cut keeps the first N modules of the organism in recruitment order (the
thesis grew its A* shapes from 3 to 10 modules that way).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from shapec.cli.form import FormOptions
from shapec.compiler.ir import Organism
from shapec.experiments.spec import RunSpec
from shapec.experiments.worker import RunContext
from shapec.trace import RunInfo

#: Cells added beyond the example organisms, in order, to grow the thesis' shapes to 10
#: modules for the A* series (benchmarks/astar_thesis.py uses this table too).
GROWTH: dict[str, list[tuple[int, int]]] = {
    "snake": [(6, 0), (7, 0), (8, 0), (9, 0)],
    "tshape": [(0, -4), (0, -5), (0, -6), (0, -7)],
    "cross": [(0, 2), (-2, 0), (3, 0), (0, -3)],
    "hshape": [(0, 2), (2, 2), (0, -2)],
    "ishape": [(-2, 0), (-2, -2), (2, 0)],
}


def load_organism(run: RunSpec) -> Organism:
    """The run's organism, cut to its first ``run.modules`` modules when asked."""
    from shapec.compiler.load import compile_file

    org = compile_file(Path(run.organism_path))
    if run.modules is None or run.modules == len(org):
        return org
    if run.modules > len(org):
        raise ValueError(
            f"{org.name} has {len(org)} modules; only the A* goal cluster can grow to {run.modules}"
        )
    return Organism(f"{org.name}{run.modules}", org.modules[: run.modules], org.description)


def goal_cells(run: RunSpec) -> tuple[str, list[tuple[int, int]]]:
    """The A* goal cluster of the run: cut, or grown with ``GROWTH`` beyond the example."""
    from shapec.compiler.goal import goal_cluster
    from shapec.compiler.load import compile_file

    org = compile_file(Path(run.organism_path))
    if run.modules is None or run.modules <= len(org):
        cut = load_organism(run)
        return cut.name, list(goal_cluster(cut))
    extra = GROWTH.get(run.organism, [])
    cells = list(org.cells()) + extra
    if run.modules > len(cells):
        raise ValueError(f"{org.name} grows to at most {len(cells)} modules")
    return f"{org.name}{run.modules}", cells[: run.modules]


def _resolve(run: RunSpec, name: str | None) -> Path | None:
    if not name:
        return None
    from shapec.experiments.spec_file import resolve_organism

    path = resolve_organism(str(name), Path(run.organism_path).parent)
    if path is None:
        raise FileNotFoundError(f"organism {name!r} (from) not found")
    return path


#: Start names of one former that mean the other's: the thesis' DAM lines are vertical.
_START_ALIASES = {
    "astar": {"lines": "vertical"},
    "dam": {"vertical": "lines", "horizontal": "lines"},
}


def _options(run: RunSpec, algo: str) -> FormOptions:
    p = run.params()
    if "start" in p:
        p["start"] = _START_ALIASES[algo].get(str(p["start"]), p["start"])
    params = [s for s in str(p.get("params", "")).split(";") if s.strip()]
    faults = [s for s in str(p.get("faults", "")).split(";") if s.strip()]
    return FormOptions(
        file=Path(run.organism_path), algo=algo, robots=run.robots, rng_seed=run.seed,
        timeout=float(p["timeout"]) if "timeout" in p else None,
        start=str(p["start"]) if "start" in p else None,
        from_file=_resolve(run, p.get("from")),  # type: ignore[arg-type]
        at=str(p["at"]) if "at" in p else None, rotate=int(p.get("rotate", 0)),
        planner=str(p.get("planner", "joint")), heuristic=str(p.get("heuristic", "assignment")),
        execute=bool(p.get("execute", False)), recruit=str(p.get("recruit", "sequential")),
        approach=str(p.get("approach", "ompl")), seed_at=str(p.get("seed_at", "center")),
        params=params, faults=faults, lock_avoidance=str(p.get("lock_avoidance", "id")),
        no_record=True,
        quiet=True,
    )  # fmt: skip


def run_dam(run: RunSpec, ctx: RunContext) -> dict[str, Any]:
    """One DAM run: the harness, the validator, the recorder when asked; the summary."""
    from shapec.cli.form_dam import build_config
    from shapec.compiler.load import compile_file
    from shapec.formers.dam.faults import parse_faults
    from shapec.formers.dam.harness import Harness
    from shapec.formers.dam.stats import summary
    from shapec.formers.dam.validate import validate

    opts = _options(run, "dam")
    cfg = build_config(opts)
    faults = parse_faults(opts.faults, "faults")
    org = load_organism(run)
    source = compile_file(opts.from_file) if opts.from_file is not None else None
    t0 = time.perf_counter()
    result = Harness(org, cfg, run.seed, source=source, faults=faults).run()
    wall = time.perf_counter() - t0
    verdict = validate(result)
    recording = None
    if ctx.record_path is not None:
        from shapec.record import record_run

        info = RunInfo(algo="dam", organism=org.name, seed=run.seed, config=cfg.as_dict(),
                       statistics=result.organism_stats)  # fmt: skip
        recording = str(record_run(result.trace, info, ctx.record_path, force=True))
    summ = summary(result, verdict, recording, wall)
    dists = [r["distance_m"] for r in result.robot_stats]
    return {
        "status": result.status,
        "completed": result.status == "formed" and verdict.valid,
        "recording": recording,
        "modules": len(org),
        "robots_used": result.robots,
        "sim_time_s": summ["sim_time_s"],
        "recruit_attempts": summ["recruit_attempts"],
        "redundant_recruits": summ["redundant_recruits"],
        "mean_distance": summ["mean_distance"],
        "min_distance": min(dists) if dists else None,
        "max_distance": max(dists) if dists else None,
        "valid": verdict.valid,
        "max_overlap": summ["max_overlap"],
        "problems": "; ".join(verdict.problems) or result.reason or None,
        "wall_s": round(wall, 4),
    }


def _grid_problem(run: RunSpec, opts: FormOptions, cluster: list[tuple[int, int]]) -> Any:
    """``form_astar.build_problem`` for a goal cluster that may be cut or grown."""
    from shapec.cli import form_astar
    from shapec.compiler.goal import goal_cluster
    from shapec.compiler.load import compile_file
    from shapec.formers.astar.problem import GridProblem, default_arena, place_goal
    from shapec.maps import GridMap, read_map

    src = goal_cluster(compile_file(opts.from_file)) if opts.from_file is not None else None
    if src is not None and len(src) > len(cluster):
        src = src[: len(cluster)]  # a cut target reconfigures from the same number of modules
    n = len(cluster)
    if opts.map_file is not None:
        grid = read_map(opts.map_file)
    elif "arena" in run.params():
        side = int(run.params()["arena"])
        grid = GridMap.empty(side, side)
    else:
        extent = max(max(abs(x), abs(y)) for x, y in cluster + (src or [(0, 0)]))
        lines = opts.start in ("vertical", "horizontal") or (
            opts.start is None and opts.planner == "joint"
        )
        grid = default_arena(n, 2 * extent + 1, lines)
    at = form_astar.parse_cell("--at", opts.at) if opts.at else grid.centre()
    goals = place_goal(cluster, at, opts.rotate)
    if src is not None:
        home = form_astar.parse_cell("from_at", str(run.params()["from_at"])) if (
            "from_at" in run.params()) else at  # fmt: skip
        starts = place_goal(src, home, 0)
    else:
        starts = form_astar._starts(opts, n, grid, at, opts.planner)
    return GridProblem(grid, tuple(starts), tuple(goals))


@dataclass(frozen=True)
class _DamFrame:
    """Where the DAM world would put the run: its arena and the grid laid on its lattice."""

    origin: tuple[float, float]
    arena: tuple[float, float]
    headings: np.ndarray


def _dam_problem(run: RunSpec, cluster: list[tuple[int, int]]) -> tuple[Any, _DamFrame]:
    """The A* problem of the DAM run with the same seed: its arena, its seed place, and the
    start poses of the DAM robots nearest the seed (the seed robot first), snapped to the grid
    that is aligned with the DAM's lattice. A* uses one robot per module; the rest stay away."""
    import dataclasses

    from shapec.cli.form_dam import build_config
    from shapec.formers.astar.problem import GridProblem, place_goal
    from shapec.formers.dam.harness import Harness
    from shapec.maps import GridMap

    cfg = dataclasses.replace(build_config(_options(run, "dam")), approach="pcontrol")
    h = Harness(load_organism(run), cfg, run.seed)
    sx, sy, _ = h.seed_pose
    ox, oy = (sx - 0.5) % 1.0, (sy - 0.5) % 1.0
    gw, gh = int(h.width - ox), int(h.height - oy)

    def cell(x: float, y: float) -> tuple[int, int]:
        return math.floor(x - ox), gh - 1 - math.floor(y - oy)

    poses = h.world.poses()
    order = [0, *sorted(range(1, len(poses)),
                        key=lambda i: math.hypot(poses[i, 0] - sx, poses[i, 1] - sy))]  # fmt: skip
    starts, chosen = [], []
    for i in order:
        c = cell(poses[i, 0], poses[i, 1])
        if c not in starts and len(starts) < len(cluster):
            starts.append(c)
            chosen.append(i)
    goals = place_goal(cluster, cell(sx, sy), 0)
    problem = GridProblem(GridMap.empty(gw, gh), tuple(starts), tuple(goals))
    frame = _DamFrame((ox, oy), (h.width, h.height), poses[chosen, 2].copy())
    return problem, frame


def run_astar(run: RunSpec, ctx: RunContext) -> dict[str, Any]:
    """One A* plan (joint or scalable), validated; with ``execute`` also driven in pymunk.

    With ``dam_starts`` the problem is the DAM run's of the same seed (see ``_dam_problem``).
    """
    from shapec.cli import form_astar

    opts = _options(run, "astar")
    name, cluster = goal_cells(run)
    if run.robots is not None and run.robots != len(cluster):
        raise ValueError(
            f"the A* formers use one robot per module ({len(cluster)}), not {run.robots}: give "
            "robots = 'default' (for DAM in the same sweep: params = 'robots=N')"
        )
    frame = None
    if run.params().get("dam_starts"):
        problem, frame = _dam_problem(run, cluster)
    else:
        problem = _grid_problem(run, opts, cluster)
    outcome = form_astar.solve(problem, opts.planner, opts.heuristic, opts.timeout, run.seed)
    s = outcome.summary
    out: dict[str, Any] = {
        "status": s["status"].lower(),
        "completed": outcome.result.status.solved and bool(s["valid"]),
        "modules": len(cluster),
        "robots_used": problem.n,
        "wall_plan_time_s": s.get("plan_time_s"),
    }
    for key in ("expansions", "generated", "cost", "moves", "steps", "makespan", "sum_of_costs",
                "lower_bound_soc", "lower_bound_makespan", "max_robot_travel",
                "robots_never_moved", "valid"):  # fmt: skip
        out[key] = s.get(key)
    executed = None
    if opts.execute and outcome.result.paths is not None:
        from shapec.experiments.execute import execute_outcome, execute_plan

        if frame is None:
            executed = execute_outcome(outcome)
        else:
            executed = execute_plan(
                outcome.result.paths, problem.grid.width, problem.grid.height,
                origin=frame.origin, arena=frame.arena, headings=frame.headings,
            )  # fmt: skip
        out.update(executed.stats())
        out["completed"] = out["completed"] and executed.status == "formed"
    if ctx.record_path is not None and outcome.result.paths is not None:
        from shapec.record import record_run

        config = {"file": str(opts.file), "modules": run.modules, **run.params()}
        stats = {k: v for k, v in out.items() if v is None or isinstance(v, str | int | float)}
        info = RunInfo(algo="astar", organism=name, seed=run.seed, config=config,
                       statistics=stats)  # fmt: skip
        trace = executed.trace if executed is not None else outcome.result.trace(problem)
        out["recording"] = str(record_run(trace, info, ctx.record_path, force=True))
    return out
