"""The DAM former behind the Former protocol: options -> DamConfig, the harness, the validator.

``prepare`` turns a ``FormTask`` and ``DamOptions`` into a ``DamProblem`` (organism, source,
map, the effective ``DamConfig``, parsed faults and what parallel recruitment waits for);
``form`` runs the harness with the run's Generator, validates the result independently and
gathers the thesis' statistics.
"""

from __future__ import annotations

import dataclasses
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

from shapec.errors import OptionError
from shapec.formers.base import FormResult, FormTask, Progress, ProgressFn, Status, Verdict
from shapec.formers.dam.options import DamOptions

if TYPE_CHECKING:
    import numpy as np

    from shapec.compiler.ir import Organism
    from shapec.formers.dam.config import DamConfig
    from shapec.formers.dam.faults import FaultSpec
    from shapec.formers.dam.group import Group
    from shapec.formers.dam.holds import Holds
    from shapec.maps import GridMap

#: Undocked modules the text lists after a time-out (the JSON has every one).
_SHOWN = 10
_STATUS = {"formed": Status.FORMED, "timeout": Status.TIMEOUT, "infeasible": Status.INFEASIBLE}


@dataclass(frozen=True)
class DamProblem:
    """One DAM run to do: what to form, from what, where, with which model and faults."""

    organism: Organism
    config: DamConfig
    faults: FaultSpec
    source: Organism | None = None
    grid: GridMap | None = None
    seed: int = 0  # recorded with the run
    holds: Holds = field(default_factory=dict)  # parallel: runtime id -> modules docked first
    group: Group | None = None  # several organisms: ``organism`` is their combined one


def build_config(task: FormTask, options: DamOptions) -> DamConfig:
    """The run's DamConfig: the options first, then every ``--param NAME=VALUE`` in order."""
    from shapec.errors import OptionError
    from shapec.formers.dam.config import DamConfig, apply_params
    from shapec.formers.dam.options import config_changes

    changes = config_changes(options)
    changes["timeout"] = float(changes["timeout"])
    if task.robots is not None:
        if task.robots < 0:
            raise OptionError("--robots", f"must be 0 (rule Five) or positive, got {task.robots}")
        changes["robots"] = task.robots
    return apply_params(dataclasses.replace(DamConfig(), **changes), list(options.params))


def check_robots(task: FormTask, cfg: DamConfig) -> None:
    """Too few robots for the organism (or the start organism) is an input error (exit 2),
    named by the option that set the count, before anything runs."""
    from shapec.errors import OptionError
    from shapec.formers.dam.arena import swarm_size

    modules = len(task.organism)
    need = max(modules, len(task.source) if task.source else 0)
    n = swarm_size(cfg, task.organism, task.source)  # the harness' count: it covers the start
    if n < need:
        start = f", starting from {len(task.source)}" if task.source else ""
        option = "--robots" if task.robots is not None else "--param"
        raise OptionError(
            option,
            f"too few robots: {n} robots cannot form {task.organism.name!r} ({modules} modules"
            f"{start}); DAM needs at least one robot a module (0 or no --robots: rule Five, "
            "5 x modules)",
        )


class DamFormer:
    """Distributed Autonomous Morphogenesis in the pymunk world."""

    name = "dam"
    description = "Distributed Autonomous Morphogenesis: every robot its own state machine"
    options_type = DamOptions

    def prepare(self, task: FormTask, options: DamOptions, rng: np.random.Generator) -> DamProblem:
        from shapec.formers.dam.faults import parse_faults
        from shapec.formers.dam.fit import check_fit
        from shapec.formers.dam.holds import recruit_holds

        faults = parse_faults(list(options.faults))
        _check_drop(faults, task)
        if task.extra:
            return self._prepare_group(task, options, faults)
        if ";" in options.seed_at:
            raise OptionError("--seed-at", "several seed places need several organisms")
        cfg = build_config(task, options)
        check_robots(task, cfg)
        check_fit(task.organism, cfg, source=task.source, grid=task.grid, record=task.record)
        holds = recruit_holds(task.organism, cfg)
        return DamProblem(task.organism, cfg, faults, task.source, task.grid, task.seed, holds)

    def _prepare_group(self, task: FormTask, options: DamOptions, faults: FaultSpec) -> DamProblem:
        """Several organisms: placed apart by the layout rule or ``--seed-at X,Y;X,Y;...``
        (the first organism's seed at the first place), one swarm for all."""
        from shapec.formers.dam.fit import check_fit
        from shapec.formers.dam.group import group_of
        from shapec.formers.dam.harness import group_size

        if task.source is not None:
            raise OptionError("--from", "reconfigures one organism; give one FILE with --from")
        places = options.seed_at if ";" in options.seed_at else ""
        first = places.split(";")[0].strip() if places else options.seed_at
        cfg = build_config(task, dataclasses.replace(options, seed_at=first))
        group = group_of(task.organisms, cfg, places)
        check_fit(group.combined, cfg, grid=task.grid, robots=group_size(cfg, group),
                  record=task.record)  # fmt: skip
        return DamProblem(group.combined, cfg, faults, None, task.grid, task.seed, {}, group)

    def form(
        self,
        problem: DamProblem,
        options: DamOptions,
        deadline: float | None,
        rng: np.random.Generator,
        progress: ProgressFn | None = None,
    ) -> FormResult:
        """Run the harness until formed, infeasible, the simulated time limit
        (``options.timeout``) or the caller's wall-clock ``deadline`` (then a ``timeout``
        whose message says the deadline came)."""
        from shapec.formers.dam.harness import Harness
        from shapec.formers.dam.outputs import summary
        from shapec.formers.dam.validate import validate

        harness = Harness(
            problem.organism, problem.config, rng, source=problem.source, grid=problem.grid,
            faults=problem.faults, holds=problem.holds, group=problem.group,
        )  # fmt: skip
        report = None
        if progress is not None:
            total, modules = harness.cfg.timeout, len(problem.organism)  # the limit resolved

            def report(t: float, docked: int) -> None:
                progress(Progress(t, total, "s sim", {"docked": f"{docked}/{modules}"}))

        wall0 = time.perf_counter()
        result = harness.run(report, deadline)
        wall = time.perf_counter() - wall0
        validation = validate(result)
        verdict = Verdict(tuple(validation.problems))
        stats = summary(result, validation, None, wall)
        if result.repairs is not None:  # self-repair: vacancies filled, their mean time
            stats["repairs"] = len(result.repairs)
            stats["repair_time_s"] = (round(sum(result.repairs) / len(result.repairs), 6)
                                      if result.repairs else None)  # fmt: skip
        if result.repair_left is not None:  # self-repair: modules that left for a repair
            stats["repair_cut_off_modules"], stats["repair_blocking_modules"] = result.repair_left
        if result.organisms:  # several organisms: one entry each
            stats["organisms"] = [dict(o) for o in result.organisms]
        if problem.group is not None and len(problem.group) > 1:  # the recording's views
            from shapec.formers.dam.group import parts

            result.trace.organisms = parts(problem.group)
        return FormResult(
            former=self.name, status=_STATUS[result.status], detail=result.status,
            message=result.reason, verdict=verdict, statistics=stats, trace=result.trace,
            info=_info(problem, result.organism_stats), native=result,
        )  # fmt: skip

    def text(self, result: FormResult, options: DamOptions) -> str:
        s = result.statistics
        modules = s["modules_docked"]
        total = len(result.native.organism)
        outcome = _outcome(result, modules, total)
        attempts = s["recruit_attempts"]
        lines = [
            f"{s['organism']}: {outcome} in {s['sim_time_s']:.1f} s simulated "
            f"({s['wall_s']:.2f} s wall), {s['robots']} robots, {attempts} recruit "
            f"attempt{'' if attempts == 1 else 's'} ({s['redundant_recruits']} redundant), "
            f"mean distance {s['mean_distance']:.2f} m",
            f"valid: {'yes' if result.verdict.valid else 'NO'} (the independent validator"
            f"{' found nothing wrong' if result.verdict.valid else ' refused the run'})",
        ]
        lines += [f"  validator: {p}" for p in result.verdict.problems]
        if "repairs" in s:
            mean = s["repair_time_s"]
            left = ""
            if s.get("repair_cut_off_modules") or s.get("repair_blocking_modules"):
                left = (f"; modules that left: {s['repair_cut_off_modules']} cut off, "
                        f"{s['repair_blocking_modules']} in the way")  # fmt: skip
            lines.append(f"  self-repair: {s['repairs']} vacancies filled"
                         + (f" (mean {mean:.1f} s open)" if mean is not None else "")
                         + left)  # fmt: skip
        for o in s.get("organisms", ()):
            when = f" at {o['time_formed_s']:.1f} s" if o["time_formed_s"] is not None else ""
            lines.append(f"  {o['name']}: {o['status']}{when}, {o['modules_docked']} of "
                         f"{o['modules']} docked, {o['recruits']} recruits")  # fmt: skip
        undocked = result.native.undocked
        lines += [f"  {u.text()}" for u in undocked[:_SHOWN]]
        if len(undocked) > _SHOWN:
            lines.append(f"  ... and {len(undocked) - _SHOWN} more (--json lists every one)")
        return "\n".join(lines)

    def write_outputs(self, result: FormResult, folder: Path) -> None:
        """The thesis' per-robot and per-organism statistics (JSON and CSV)."""
        from shapec.formers.dam.outputs import write_stats

        write_stats(result.native, folder, result.statistics)


def _check_drop(faults: FaultSpec, task: FormTask) -> None:
    """``drop=K`` takes K modules besides the seeds: refuse more than the organisms have."""
    room = sum(len(o) - 1 for o in task.organisms)
    if faults.drop > room:
        names = "+".join(o.name for o in task.organisms)
        raise OptionError("--fault", f"drop={faults.drop} is more than the {room} modules "
                          f"{names!r} has besides its seed")  # fmt: skip


def _outcome(result: FormResult, docked: int, total: int) -> str:
    if result.status is Status.FORMED:
        return "formed"
    from shapec.formers.dam.blocked import summary

    why = "; ".join(w for w in (result.message, summary(list(result.native.undocked))) if w)
    return f"{result.status.value}: {docked} of {total} docked{f' ({why})' if why else ''}"


def _info(problem: DamProblem, statistics: dict[str, Any]) -> Any:
    from shapec.compiler.dam import plan_list, sequence
    from shapec.trace import RunInfo

    org = problem.organism
    lines = [f"organism {org.name}: {len(org)} modules"]
    lines += [f"  {i + 1}: module {r} side {s}" for i, (r, s) in enumerate(plan_list(org))]
    lines.append("sequence: " + " ".join(sequence(org)))
    return RunInfo(
        algo="dam", organism=org.name, seed=problem.seed,
        config={**problem.config.as_dict(), "faults": problem.faults.as_dict()},
        plan_text="\n".join(lines), statistics=statistics,
    )  # fmt: skip


FORMER = DamFormer()
