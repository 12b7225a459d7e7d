"""One sweep run of any registered former, through the Former protocol -> its statistics.

``run_former`` reads the run's options with the former's own options class (the same parsing
and checks as ``shapec form``), builds the task (a spec's ``modules`` keeps the first N modules
in recruitment order, or grows the thesis' shapes beyond the example with ``GROWTH``, as the
thesis grew its A* shapes to 10 modules), prepares, forms, records when asked and returns the
former's statistics as one flat row. Sweep-only keys of the A* former: ``arena`` (an empty
square map of that side), ``from_at`` (where the ``from`` organism stands), ``dam_starts`` (the
problem of the DAM run with the same seed: its arena and start poses; ``recruit``, ``approach``
and ``params`` then configure that DAM run). A DAM run's ``order`` applies when the organism
is compiled; ``strict`` refuses, before any run of the sweep starts, an organism that is not
provably formable (with every diagnostic). Imported only inside worker processes.
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any

import numpy as np

from shapec.compiler.ir import Module, Organism
from shapec.errors import OptionError
from shapec.experiments.spec import RunSpec
from shapec.experiments.worker import RunContext
from shapec.formers import registry
from shapec.formers.base import FormResult, FormTask, deadline_for
from shapec.formers.options import build
from shapec.lattice import CHILD_SIDES, DIRECTIONS, Cell

#: Cells added beyond the example organisms, in order, to grow the thesis' shapes to 10
#: modules for the A* series (benchmarks/astar_thesis.py uses this table too).
GROWTH: dict[str, list[Cell]] = {
    "snake": [(6, 0), (7, 0), (8, 0), (9, 0)],
    "tshape": [(0, -4), (0, -5), (0, -6), (0, -7)],
    "cross": [(0, 2), (-2, 0), (3, 0), (0, -3)],
    "hshape": [(0, 2), (2, 2), (0, -2)],
    "ishape": [(-2, 0), (-2, -2), (2, 0)],
}
#: The share of a sweep's per-run budget (``run_timeout``) a former may use before it stops
#: itself; the rest is left for validating and returning the row before the hard limit.
BUDGET_SHARE = 0.95


def grow(org: Organism, cells: list[Cell], name: str) -> Organism:
    """``org`` with a module docked on each of ``cells`` in turn (each beside a module)."""
    modules = list(org.modules)
    where = {m.cell: m for m in modules}
    for cell in cells:
        for d, (dx, dy) in enumerate(DIRECTIONS):
            parent = where.get((cell[0] - dx, cell[1] - dy))
            if parent is None:
                continue
            side_index = (d - parent.heading) % 4
            side = (
                "FRBL"[side_index]
                if parent.parent is None
                else {3: "L", 2: "M", 1: "R"}.get(side_index)
            )
            if side is None or (parent.parent is not None and side not in CHILD_SIDES):
                continue
            module = Module(len(modules), parent.id, side, cell, (d + 2) % 4)
            modules.append(module)
            where[cell] = module
            break
        else:
            raise ValueError(f"{org.name}: growth cell {cell} touches no module")
    return Organism(name, tuple(modules), org.description)


def load_organism(run: RunSpec, order: str = "written") -> Organism:
    """The run's organism in the recruitment ``order`` (``formable``: siblings re-ordered so
    that every module stays reachable), then cut to its first ``run.modules`` modules, or grown
    with GROWTH."""
    from shapec.compiler.load import compile_file

    org = compile_file(Path(run.organism_path), order)
    if run.modules is None or run.modules == len(org):
        return org
    if run.modules < len(org):
        return Organism(f"{org.name}{run.modules}", org.modules[: run.modules], org.description)
    extra = GROWTH.get(run.organism, [])
    if run.modules > len(org) + len(extra):
        raise ValueError(f"{org.name} grows to at most {len(org) + len(extra)} modules")
    return grow(org, extra[: run.modules - len(org)], f"{org.name}{run.modules}")


def goal_cells(run: RunSpec) -> tuple[str, list[Cell]]:
    """The name and goal cluster of the run's (cut or grown) organism."""
    from shapec.compiler.goal import goal_cluster

    org = load_organism(run)
    return org.name, list(goal_cluster(org))


def _resolve(run: RunSpec, name: Any) -> Path | None:
    if not name:
        return None
    from shapec.experiments.spec_file import resolve_organism

    path = resolve_organism(str(name), Path(run.organism_path).parent)
    if path is None:
        raise FileNotFoundError(f"organism {name!r} (from) not found")
    return path


def run_options(run: RunSpec) -> tuple[Any, dict[str, Any], Path | None]:
    """The run's options object (checked as ``shapec form`` checks them), its sweep-only
    keys, and the ``from`` organism's path."""
    plugin = registry.entry(run.algo)
    params = dict(run.params())
    extras = {k: params.pop(k) for k in list(params) if k in plugin.sweep_keys}
    source = _resolve(run, params.pop("from", None))
    if "start" in params:
        params["start"] = plugin.start_aliases.get(str(params["start"]), params["start"])
    options = build(plugin.options, params)
    if getattr(options, "params", None):  # robots=... beside the robots axis: which wins?
        given = set(params) | ({"robots"} if run.robots is not None else set())
        registry.check_conflicts(run.algo, list(options.params), given, "params")
    return options, extras, source


def check_run(run: RunSpec, *, record: bool = False) -> None:
    """Build what ``run_former`` builds before forming (options, organisms, the prepared
    problem), so a sweep refuses a bad run before any runs (``shapec.experiments.checks``);
    ``record``: whether the sweep records its runs."""
    from shapec import ranges

    if run.robots is not None:
        ranges.robots("robots", run.robots)
    ranges.seed("seeds", run.seed)
    _prepare(run, record)


def deadline(run: RunSpec, options: Any, started: float) -> float | None:
    """The run's wall-clock deadline: the former's own (``deadline_for``), or earlier when the
    sweep gives each run a budget (``run_timeout``, counted from ``started``): the former then
    stops itself at ``BUDGET_SHARE`` of it, as a ``timeout`` with its statistics, before the
    worker's hard limit interrupts it and leaves a row without them."""
    own = deadline_for(options)
    if run.run_timeout is None:
        return own
    budget = started + BUDGET_SHARE * run.run_timeout
    return budget if own is None else min(own, budget)


def run_former(run: RunSpec, ctx: RunContext) -> dict[str, Any]:
    """One run of the former ``run.algo``: its statistics as one flat row."""
    started = time.perf_counter()
    former = registry.get(run.algo)
    options, task, problem, rng = _prepare(run, ctx.record_path is not None)
    result = former.form(problem, options, deadline(run, options, started), rng)
    if ctx.record_path is not None and result.trace is not None and result.info is not None:
        from shapec.record import record_run

        result.statistics["recording"] = str(
            record_run(result.trace, result.info, ctx.record_path, force=True)
        )
    return row(result, task)


def _prepare(
    run: RunSpec, record: bool = False
) -> tuple[Any, FormTask, Any, np.random.Generator]:
    """The run's options, task, prepared problem and generator, ready to form (``record``:
    whether it will be recorded)."""
    from shapec.compiler.load import compile_file

    options, extras, source_path = run_options(run)
    order = getattr(options, "order", "written")
    organism = load_organism(run, order)
    also = tuple(compile_file(Path(p), order) for p in run.also_paths)
    if also and not registry.entry(run.algo).several:
        raise OptionError("organisms", f"{run.organism}: {run.algo} forms one organism a run "
                          f"(several: {', '.join(registry.several())})")  # fmt: skip
    task = FormTask(
        organism, compile_file(source_path) if source_path else None,
        robots=run.robots, seed=run.seed, source_file=source_path, extra=also, record=record,
    )  # fmt: skip
    rng = np.random.default_rng(run.seed)
    problem = _sweep_problem(run, task, options, extras, rng)
    if getattr(options, "strict", False):
        # A sweep cannot refuse runs one by one: check_run raises this before any run starts.
        registry.warnings(run.algo, task, problem, options, path=Path(run.organism_path))
    return options, task, problem, rng


def row(result: FormResult, task: FormTask) -> dict[str, Any]:
    """The flat row of a finished run: shared columns, then the former's own
    (``registry.sweep_row``; a former without one: its statistics' scalars)."""
    s = result.statistics
    out: dict[str, Any] = {
        "status": result.status.value,
        "detail": result.detail,
        "completed": result.formed,
        "recording": s.get("recording"),
        "modules": sum(len(o) for o in task.organisms),
    }
    own = registry.sweep_row(result.former)
    if own is not None:
        out.update(own(result))
    else:
        out.update({k: v for k, v in s.items() if isinstance(v, str | int | float | bool)})
    if s.get("organisms"):  # a group: one entry per organism (the table's extra column)
        out["organisms"] = [dict(o) for o in s["organisms"]]
    out["valid"] = s.get("valid", result.verdict.valid)
    out["problems"] = "; ".join(result.verdict.problems) or result.message or None
    return out


def _sweep_problem(
    run: RunSpec, task: FormTask, options: Any, extras: dict[str, Any], rng: np.random.Generator
) -> Any:
    """The problem of a sweep run through the former's ``sweep_prepare`` (with its sweep-only
    keys; ``dam_starts`` hands it the DAM run's start layout with the same seed)."""
    prepare = registry.hook(run.algo, "sweep_prepare")
    if prepare is None:
        return registry.get(run.algo).prepare(task, options, rng)
    layout = None
    if extras.get("dam_starts"):
        layout = _layout(run, task, extras)
    return prepare(task, options, extras, rng, layout)


def _layout(run: RunSpec, task: FormTask, extras: dict[str, Any]) -> dict[str, Any]:
    """The start layout of the DAM run with this run's seed (``recruit``, ``approach``,
    ``params`` and ``start`` configure it, as that run would be configured)."""
    owner = registry.capable("start_layout")  # the DAM former
    layout = registry.hook(owner.name, "start_layout") if owner is not None else None
    if owner is None or layout is None:
        raise OptionError("dam_starts", "no former declares a start layout")
    keys = {k: extras[k] for k in ("recruit", "approach", "params") if k in extras}
    if "start" in dict(run.params()):
        start = run.params()["start"]
        keys["start"] = owner.start_aliases.get(str(start), start)
    return layout(task, keys, run.seed)
