"""``shapec form --algo dam``: run the DAM former, validate, write statistics, record.

Options map onto ``DamConfig`` (flags first, then every ``--param NAME=VALUE``). The run goes
into a new folder ``runs/<shape>-dam-s<seed>`` (never reused): robots/organism statistics as
JSON and CSV, ``summary.json`` and, unless ``--no-record``, the ``.rrd`` recording. Exit code 0
when the organism formed and the validator accepts it, 1 on a time-out, an infeasible run (too
few working robots left; the reason goes to stderr) or an invalid run. ``--fault NAME=VALUE``
(several allowed) injects faults (``shapec.formers.dam.faults``).
"""

from __future__ import annotations

import json
import sys
import time
from pathlib import Path

from shapec.cli.form import FormOptions
from shapec.errors import OptionError


def build_config(opts: FormOptions):
    """The run's DamConfig from the command-line options."""
    from shapec.formers.dam.config import DamConfig, apply_params, choice, parse_seed_at

    changes: dict[str, object] = {
        "recruit": choice("--recruit", "recruit", opts.recruit),
        "approach": choice("--approach", "approach", opts.approach),
        "lock_avoidance": choice("--lock-avoidance", "lock_avoidance", opts.lock_avoidance),
    }
    parse_seed_at(opts.seed_at)
    changes["seed_at"] = opts.seed_at
    if opts.start is not None:
        changes["start"] = choice("--start", "start", opts.start)
    if opts.robots is not None:
        if opts.robots < 0:
            raise OptionError("--robots", f"must be 0 (rule Five) or positive, got {opts.robots}")
        changes["robots"] = opts.robots
    if opts.timeout is not None:
        if not opts.timeout > 0:
            raise OptionError("--timeout", f"must be positive, got {opts.timeout}")
        changes["timeout"] = float(opts.timeout)
    import dataclasses

    return apply_params(dataclasses.replace(DamConfig(), **changes), opts.params)


def run(opts: FormOptions) -> int:
    from shapec.compiler.load import compile_file
    from shapec.formers.dam.faults import parse_faults
    from shapec.formers.dam.harness import Harness
    from shapec.formers.dam.stats import summary, write_stats
    from shapec.formers.dam.validate import validate
    from shapec.runs import check_target, new_run_dir
    from shapec.trace import RunInfo

    faults = parse_faults(opts.faults)
    cfg = build_config(opts)
    org = compile_file(opts.file)
    source = compile_file(opts.from_file) if opts.from_file is not None else None
    if opts.record is not None and not opts.no_record:
        # Before the run, not after it: a folder or an existing file there is refused now.
        check_target(opts.record, opts.force, "recording file")
    grid = None
    if opts.map_file is not None:
        from shapec.maps import read_map

        grid = read_map(opts.map_file)
    harness = Harness(org, cfg, opts.rng_seed, source=source, grid=grid, faults=faults)
    wall0 = time.perf_counter()
    if opts.quiet or opts.json:
        result = harness.run()
    else:
        result = _run_with_progress(harness, cfg.timeout, len(org))
    wall = time.perf_counter() - wall0
    validation = validate(result)
    out = new_run_dir(opts.out_dir, f"{org.name}-dam-s{opts.rng_seed}")
    recording: str | None = None
    info = RunInfo(
        algo="dam", organism=org.name, seed=opts.rng_seed,
        config={**cfg.as_dict(), "faults": faults.as_dict()},
        plan_text=_plan_text(org), statistics=result.organism_stats,
    )  # fmt: skip
    if not opts.no_record:
        from shapec.record import record_run

        path = opts.record if opts.record is not None else out / f"{org.name}.rrd"
        recording = str(record_run(result.trace, info, Path(path), force=opts.force))
    summ = summary(result, validation, recording, wall)
    summ["out_dir"] = str(out)
    write_stats(result, out, summ)
    if opts.json:
        print(json.dumps(summ))
    else:
        _print_human(summ)
    if not validation.valid:
        for p in validation.problems:
            print(f"error: invalid run: {p}", file=sys.stderr)
        return 1
    if result.status == "infeasible":
        print(f"error: infeasible: {result.reason}", file=sys.stderr)
    return 0 if result.status == "formed" else 1


def _plan_text(org) -> str:
    from shapec.compiler.dam import plan_list, sequence

    lines = [f"organism {org.name}: {len(org)} modules"]
    lines += [f"  {i + 1}: module {r} side {s}" for i, (r, s) in enumerate(plan_list(org))]
    lines.append("sequence: " + " ".join(sequence(org)))
    return "\n".join(lines)


def _run_with_progress(harness, timeout: float, modules: int):
    from rich.console import Console
    from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn

    with Progress(
        TextColumn("[bold]DAM[/] {task.fields[shape]}"),
        BarColumn(),
        TextColumn("{task.completed:5.1f}/{task.total:.0f} s sim"),
        TextColumn("{task.fields[docked]}/{task.fields[modules]} docked"),
        TimeElapsedColumn(),
        transient=True,
        console=Console(stderr=True),
    ) as bar:
        task = bar.add_task("run", total=timeout, shape=harness.org.name, docked=1,
                            modules=modules)  # fmt: skip

        def progress(t: float, docked: int) -> None:
            bar.update(task, completed=min(t, timeout), docked=docked)

        return harness.run(progress)


def _print_human(s: dict) -> None:
    print(
        f"{s['organism']}: {s['status']} in {s['sim_time_s']:.1f} s simulated "
        f"({s['wall_s']:.2f} s wall), {s['robots']} robots, {s['recruit_attempts']} recruit "
        f"attempts ({s['redundant_recruits']} redundant), mean distance "
        f"{s['mean_distance']:.2f} m, valid: {s['valid']}"
    )
    print(f"statistics: {s['out_dir']}")
    if s["recording"]:
        print(f"recording: {s['recording']}")
