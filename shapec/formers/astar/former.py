"""The A* formers behind the Former protocol: the grid problem, a planner, the validator.

``prepare`` places the goal cluster on a map (the organism upright, map cells x = column,
y = row from the top) and lays out the start cells; ``form`` runs the joint thesis A* or the
scalable planner, re-checks the plan with the independent validator, measures it and, with
``--execute``, drives it in the DAM's physics world (then "formed" means the execution formed).
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from shapec.errors import InfeasibleError, OptionError
from shapec.formers.astar.options import DEFAULT_TIMEOUT_S, AstarOptions
from shapec.formers.base import FormResult, FormTask, Progress, ProgressFn, Status, Verdict

if TYPE_CHECKING:
    import numpy as np

    from shapec.compiler.ir import Organism
    from shapec.formers.astar.problem import GridProblem, PlanResult
    from shapec.lattice import Cell
    from shapec.maps import GridMap
    from shapec.trace import GridTrace

#: The planners' finer outcomes -> the shared status.
_STATUS = {
    "EXACT": Status.FORMED, "SOLVED": Status.FORMED, "TIMEOUT": Status.TIMEOUT,
    "INFEASIBLE": Status.INFEASIBLE, "INVALID_START": Status.INFEASIBLE, "FAILED": Status.FAILED,
}  # fmt: skip


@dataclass(frozen=True)
class AstarProblem:
    """One A* run to do: the grid problem, and what names the run in its record."""

    grid: GridProblem
    organism: str
    seed: int = 0
    config: dict[str, Any] | None = None  # what the run was asked, for the recording
    #: Where --execute drives the plan: ``execute_plan``'s origin / arena / headings (None:
    #: the map itself, with a free ring around it).
    frame: dict[str, Any] | None = None
    #: Several organisms: each one's name and its goals' slice of ``grid.goals``.
    parts: tuple[tuple[str, int, int], ...] = ()


#: Empty lattice columns between two organisms' goal clusters planned together.
CLUSTER_MARGIN = 2
#: Time ``solve`` keeps after the planner for the independent validator and the statistics:
#: seconds, plus per agent-step of the plan, its length guessed as the map's width + height
#: (the validator took 0.25-0.37 us CPU an agent-step, 1,000 x 110 and 10,000 x 550, unloaded;
#: four times that is kept for a quarter of a core under load: 5.2 s of a 120 s limit for
#: 10,000 agents on 256 x 256, 0.18 s for 1,000 on 64 x 64).
CHECK_S = 0.05
CHECK_S_PER_CELL = 1e-6


def clusters_apart(organisms: Sequence[Organism]) -> tuple[list[Cell], list[tuple[str, int, int]]]:
    """Several organisms' goal clusters as one, left to right, bounding boxes
    ``CLUSTER_MARGIN`` columns apart and centred on the first one's middle row (the first
    seed at (0, 0)); each organism's name and slice of the cluster."""
    from shapec.compiler.goal import goal_cluster

    cluster: list[Cell] = []
    parts: list[tuple[str, int, int]] = []
    right, mid = 0, 0
    for k, org in enumerate(organisms):
        cells = list(goal_cluster(org))
        xs, ys = [c[0] for c in cells], [c[1] for c in cells]
        if k == 0:
            ox, oy, mid = 0, 0, (min(ys) + max(ys)) // 2
        else:
            ox, oy = right + CLUSTER_MARGIN + 1 - min(xs), mid - (min(ys) + max(ys)) // 2
        right = ox + max(xs)
        parts.append((org.name, len(cluster), len(cluster) + len(cells)))
        cluster += [(x + ox, y + oy) for x, y in cells]
    return cluster, parts


def organism_entries(problem: AstarProblem, paths: np.ndarray | None) -> list[dict[str, Any]]:
    """One entry per organism of a several-organism plan: formed when every goal cell of it is
    occupied at the end, the step from which it stays so, the goal cells occupied."""
    goals = problem.grid.goals
    out = []
    for name, lo, hi in problem.parts:
        mine = {tuple(g) for g in goals[lo:hi]}
        held = [] if paths is None else [
            sum(1 for x, y in step.tolist() if (x, y) in mine) for step in paths
        ]  # fmt: skip
        formed = bool(held) and held[-1] == len(mine)
        since = len(held) - 1
        while formed and since > 0 and held[since - 1] == len(mine):
            since -= 1
        out.append({"name": name, "status": "formed" if formed else "not formed",
                    "time_formed_steps": since if formed else None, "modules": len(mine),
                    "modules_docked": held[-1] if held else 0})  # fmt: skip
    return out


def robot_organisms(goals: Sequence[Cell], parts: Sequence[tuple[str, int, int]],
                    final: np.ndarray) -> list[int | None]:
    """The organism (index into ``parts``) of each robot: the one whose goal cell it ends on
    (None: on no goal cell)."""
    owner = {tuple(map(int, g)): k for k, (_, lo, hi) in enumerate(parts) for g in goals[lo:hi]}
    return [owner.get((int(x), int(y))) for x, y in final.tolist()]


def name_organisms(trace: GridTrace, parts: Sequence[tuple[str, int, int]]) -> None:
    """Several organisms: the trace's goal slices, and each robot event's organism."""
    import dataclasses

    from shapec.trace import Part

    trace.organisms = [Part(name, lo, hi) for name, lo, hi in parts]
    owner = robot_organisms(trace.goal_cells, parts, trace.paths[-1])
    trace.events = [
        dataclasses.replace(e, organism=owner[e.robot]) if e.robot is not None else e
        for e in trace.events
    ]


@dataclass(frozen=True)
class Outcome:
    """A finished plan with its problem (kept for the text report and the recorder)."""

    problem: GridProblem
    result: PlanResult
    name: str
    #: Several organisms: each one's name and its goals' slice of ``problem.goals``.
    parts: tuple[tuple[str, int, int], ...] = ()


def parse_cell(option: str, text: str) -> tuple[int, int]:
    """``X,Y`` as two integers, or an OptionError naming ``option``."""
    parts = text.split(",")
    try:
        x, y = (int(p) for p in parts)
    except ValueError:
        raise OptionError(option, f"expected X,Y (two integers), got {text!r}") from None
    return x, y


def robots_for(task: FormTask, modules: int) -> int:
    """One robot per module: the A* formers move exactly the goal cluster's robots."""
    n = task.robots if task.robots is not None else modules
    if n <= 0:
        raise OptionError("--robots", "must be a positive number of robots for the A* former")
    if n < modules:  # an input error (exit 2), as too many is
        raise OptionError(
            "--robots", f"too few robots: {n} robots for an organism of {modules} modules; "
            "the A* formers need one robot per module (leave --robots out)",
        )  # fmt: skip
    if n > modules:
        raise OptionError(
            "--robots", f"{n} robots for {modules} goal cells: the A* formers need one robot "
            "per module (leave --robots out)",
        )  # fmt: skip
    return n


def arena(task: FormTask, options: AstarOptions, cluster: list[Cell], src: list[Cell] | None):
    """The map: the given one, or an open arena sized for the cluster and the start layout."""
    from shapec.formers.grid import default_arena

    if task.grid is not None:
        return task.grid
    extent = max(max(abs(x), abs(y)) for x, y in cluster + (src or [(0, 0)]))
    lines = options.start_layout in ("vertical", "horizontal") and options.starts_file is None
    return default_arena(len(cluster), 2 * extent + 1, lines)


def start_cells(
    options: AstarOptions, n: int, grid: GridMap, at: Cell, rng: np.random.Generator
) -> list[Cell]:
    """Start cells from a .scen file, a line layout next to the goal, or seeded random cells."""
    from shapec.formers.grid import line_starts, random_starts
    from shapec.maps import check_scen_fits, read_scen

    if options.starts_file is not None:
        path = Path(options.starts_file)
        entries = read_scen(path)
        if len(entries) < n:
            raise OptionError("--starts", f"{path} has {len(entries)} starts, need {n}")
        check_scen_fits(entries[:n], grid, path)
        return [e.start for e in entries[:n]]
    if options.start_layout == "random":
        return random_starts(n, grid, rng)
    return line_starts(options.start_layout, n, grid, at)


def grid_problem(
    task: FormTask,
    options: AstarOptions,
    cluster: list[Cell],
    rng: np.random.Generator,
    src: list[Cell] | None = None,
    src_at: Cell | None = None,
) -> GridProblem:
    """The grid problem of forming ``cluster`` (lattice cells) as ``task`` and ``options`` say."""
    from shapec.formers.astar.problem import GridProblem, place_goal

    if src is not None and options.start is not None:
        raise OptionError("--start", "give only one of --start, --starts, --from")
    if src is not None and options.starts_file is not None:
        raise OptionError("--starts", "give only one of --start, --starts, --from")
    n = robots_for(task, len(cluster))
    if src is not None and len(src) != n:
        raise InfeasibleError(
            f"error: --from has {len(src)} modules, the goal has {n}: reconfiguration needs "
            "the same number of robots"
        )
    grid = arena(task, options, cluster, src)
    at = parse_cell("--at", options.at) if options.at else grid.centre()
    if not grid.inside(at):
        raise OptionError("--at", f"{at} is off the {grid.width}x{grid.height} map")
    goals = place_goal(cluster, at, int(options.rotate))
    if src is not None:
        starts = place_goal(src, src_at or at, 0)
    else:
        starts = start_cells(options, n, grid, at, rng)
    return GridProblem(grid, tuple(starts), tuple(goals))


def solve(
    problem: GridProblem,
    options: AstarOptions,
    deadline: float | None,
    rng: np.random.Generator,
    progress: ProgressFn | None = None,
) -> tuple[PlanResult, dict[str, Any], Verdict]:
    """Run the chosen planner, then the independent validator; the statistics of the plan."""
    from shapec.formers.astar import joint, lacam, pibt, scalable
    from shapec.formers.astar.measures import plan_stats
    from shapec.formers.astar.options import ANONYMOUS_PLANNERS, LABELLED_PLANNERS
    from shapec.formers.astar.validate import validate_plan

    allowed = LABELLED_PLANNERS if problem.labelled else ANONYMOUS_PLANNERS
    if options.planner not in allowed:
        kind = "labelled" if problem.labelled else "anonymous"
        raise OptionError("--planner", f"{options.planner} does not plan {kind} goals; "
                          f"choose {' or '.join(allowed)}")  # fmt: skip
    if deadline is None:
        deadline = time.perf_counter() + DEFAULT_TIMEOUT_S
    report = _search_progress(progress, deadline) if progress is not None else None
    plan_by = deadline - check_time(problem)  # the validator runs within the limit too
    if options.planner == "joint":
        result = joint.plan(
            problem, heuristic=options.heuristic, deadline=plan_by, rng=rng,
            weight=options.weight, progress=report,
        )  # fmt: skip
    elif options.planner in LABELLED_PLANNERS:
        planner = lacam.plan if options.planner == "lacam" else pibt.plan
        result = planner(problem, deadline=plan_by, rng=rng, progress=report)
    else:
        result = scalable.plan(problem, deadline=plan_by, rng=rng, progress=report)
    summary = plan_stats(problem, result)
    problems: tuple[str, ...] = ()
    if result.paths is not None:
        check = validate_plan(
            problem.grid, problem.starts, problem.goals, result.paths,
            sequential=result.sequential, labelled=problem.labelled,
        )  # fmt: skip
        problems = tuple(check.problems)
        summary["final_cells"] = [[int(x), int(y)] for x, y in result.paths[-1]]
    else:
        summary["final_cells"] = None
    # valid: the validator found nothing wrong; None when there is no plan to check.
    summary["valid"] = None if result.paths is None else not problems
    summary["problems"] = list(problems)
    summary["message"] = result.message
    if options.planner == "joint" and result.status.value == "TIMEOUT" and problem.n > 12:
        summary["message"] += "; the joint state space grows exponentially: try --planner scalable"
    return result, summary, Verdict(problems)


def check_time(problem: GridProblem) -> float:
    """Seconds kept for validating and measuring a plan of ``problem`` (``CHECK_S_PER_CELL``;
    anonymous robots: the minimum-sum assignment of the sum-of-costs bound too)."""
    from shapec.formers.astar.bounds import ASSIGNMENT_S_PER_ENTRY, EXACT_MAX_ROBOTS

    steps = problem.grid.width + problem.grid.height
    keep = CHECK_S + CHECK_S_PER_CELL * problem.n * steps
    if not problem.labelled and problem.n <= EXACT_MAX_ROBOTS:
        keep += ASSIGNMENT_S_PER_ENTRY * problem.n**2
    return keep


def _search_progress(progress: ProgressFn, deadline: float) -> Any:
    """Adapt a planner's ``progress(dict)`` reports to the shared Progress type."""
    start = time.perf_counter()
    limit = deadline - start

    def report(fields: dict[str, Any]) -> None:
        progress(Progress(time.perf_counter() - start, limit, "s", dict(fields)))

    return report


def run_config(task: FormTask, options: AstarOptions) -> dict[str, Any]:
    """What the run was asked (the recording's configuration)."""
    import dataclasses

    return {
        "file": str(task.file) if task.file else None,
        "map": str(task.map_file) if task.map_file else None,
        "from": str(task.source_file) if task.source_file else None,
        "robots": task.robots, "seed": task.seed, **dataclasses.asdict(options),
    }  # fmt: skip


def scenario_problem(
    grid: GridMap, starts: list[Cell], goals: list[Cell], labelled: bool, name: str,
    config: dict[str, Any],
) -> AstarProblem:  # fmt: skip
    """The problem of a MovingAI scenario (``shapec plan``; ``FormerPlugin.scenario``): these
    starts and goals on ``grid``, labelled (robot i to goal i) or anonymous."""
    from shapec.formers.astar.problem import GridProblem

    problem = GridProblem(grid, tuple(starts), tuple(goals), labelled=labelled)
    if labelled:  # its compiled kernels load (or compile, once) before the caller's clock
        import shapec.formers.astar.lacam  # noqa: F401
    return AstarProblem(problem, name, 0, config)


class AstarFormer:
    """Central grid planning: the thesis' joint A* or the scalable planner."""

    name = "astar"
    description = "central grid planning: the thesis' joint A* or the scalable planner"
    options_type = AstarOptions

    def prepare(
        self, task: FormTask, options: AstarOptions, rng: np.random.Generator
    ) -> AstarProblem:
        from shapec.compiler.goal import goal_cluster

        if task.extra:  # several organisms: their clusters apart, planned together
            if task.source is not None:
                raise OptionError("--from", "reconfigures one organism; give one FILE")
            cluster, parts = clusters_apart(task.organisms)
            problem = grid_problem(task, options, cluster, rng)
            name = "+".join(o.name for o in task.organisms)
            return AstarProblem(problem, name, task.seed, run_config(task, options),
                                parts=tuple(parts))  # fmt: skip
        cluster = list(goal_cluster(task.organism))
        src = list(goal_cluster(task.source)) if task.source is not None else None
        problem = grid_problem(task, options, cluster, rng, src)
        return AstarProblem(problem, task.organism.name, task.seed, run_config(task, options))

    def form(
        self,
        problem: AstarProblem,
        options: AstarOptions,
        deadline: float | None,
        rng: np.random.Generator,
        progress: ProgressFn | None = None,
    ) -> FormResult:
        """Plan before ``deadline``; with ``options.execute``, drive the plan in pymunk."""
        from shapec.trace import RunInfo

        grid = problem.grid
        result, summary, verdict = solve(grid, options, deadline, rng, progress)
        status = _STATUS[result.status.value]
        outcome = Outcome(grid, result, problem.organism, problem.parts)
        trace = None
        if result.status.value not in ("INFEASIBLE", "INVALID_START"):
            trace = result.trace(grid)
            if problem.parts:
                name_organisms(trace, problem.parts)
        if options.execute and result.paths is not None and verdict.valid:
            from shapec.formers.astar.execute import execute_plan_on_map

            executed = execute_plan_on_map(grid, result.paths, frame=problem.frame)
            summary.update(
                {f"executed_{k}" if k != "exec_status" else "executed_status": v
                 for k, v in executed.stats().items()}
            )  # fmt: skip
            trace = executed.trace
            if executed.status != "formed":
                status = Status.TIMEOUT
                summary["message"] = (summary["message"] + "; " if summary["message"] else "") + (
                    "the plan is valid but its execution in the physics world timed out"
                )
        summary["status"] = status.value
        summary["detail"] = result.status.value.lower()
        if options.paths:
            import numpy as np

            paths = result.paths
            summary["paths"] = None if paths is None else np.transpose(paths, (1, 0, 2)).tolist()
        summary["organism"] = problem.organism
        summary["seed"] = problem.seed
        if problem.parts:
            summary["organisms"] = organism_entries(problem, result.paths)
        info = RunInfo(
            algo=self.name, organism=problem.organism, seed=problem.seed,
            config=problem.config or {},
            statistics={k: v for k, v in summary.items() if k != "final_cells"},
        )  # fmt: skip
        return FormResult(
            former=self.name, status=status, detail=result.status.value.lower(),
            message=summary["message"], verdict=verdict, statistics=summary, trace=trace,
            info=info, native=outcome,
        )  # fmt: skip

    def text(self, result: FormResult, options: AstarOptions) -> str:
        from shapec.formers.astar.text import text_report

        return text_report(result, options)

    def write_outputs(self, result: FormResult, folder: Path) -> None:
        """Per-robot statistics (robots.json, robots.csv: start, goal, moves) and the plan
        (plan.csv: every robot's cell at every step), as the DAM former writes its robots'."""
        from shapec.formers.astar.outputs import write_outputs

        write_outputs(result.native.problem, result.native.result, folder, result.native.parts)


FORMER = AstarFormer()
