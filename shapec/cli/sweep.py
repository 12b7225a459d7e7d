"""``shapec sweep``: many seeded runs (TOML spec, preset or flags) on worker processes or Dask.

Thin: builds the SweepSpec, shows a progress bar, calls ``shapec.experiments.sweep.run_sweep``
and writes the sweep folder's report.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Annotated

import typer

from shapec.cli.progress import PROGRESS_HELP
from shapec.errors import OptionError

if TYPE_CHECKING:
    from shapec.experiments.spec import SweepSpec
    from shapec.experiments.sweep import SweepSummary

DEFAULT_SWEEPS_DIR = Path("runs") / "sweeps"


def sweep(
    spec_file: Annotated[
        Path | None, typer.Argument(help="Sweep spec (.toml); or use --preset or the flags.")
    ] = None,
    preset: Annotated[
        str | None,
        typer.Option("--preset", help="A shipped sweep: dam-robots, dam-starts, ... (--list)."),
    ] = None,
    list_presets: Annotated[
        bool, typer.Option("--list", help="List the presets and exit.")
    ] = False,
    out: Annotated[
        Path | None,
        typer.Option("--out", help="Sweep folder (results.csv); default runs/sweeps/NAME."),
    ] = None,
    workers: Annotated[
        int | None,
        typer.Option("--workers", help="Worker processes (default: all cores; 0: this process)."),
    ] = None,
    cluster: Annotated[
        str | None,
        typer.Option("--cluster", help="Dask scheduler address, e.g. tcp://host:8786."),
    ] = None,
    record: Annotated[
        bool, typer.Option("--record", help="Write one recording per run (recordings/).")
    ] = False,
    retry_failed: Annotated[
        bool, typer.Option("--retry-failed", help="Run crashed and timed-out runs again.")
    ] = False,
    dry_run: Annotated[
        bool, typer.Option("--dry-run", help="Print the runs (and which are done); run nothing.")
    ] = False,
    no_report: Annotated[
        bool, typer.Option("--no-report", help="Do not write report.md after the sweep.")
    ] = False,
    quiet: Annotated[bool, typer.Option("--quiet", help="No progress bar.")] = False,
    progress: Annotated[
        str, typer.Option("--progress", metavar="auto|plain|off", help="Runs done on stderr: "
                          + PROGRESS_HELP)
    ] = "auto",
    name: Annotated[str | None, typer.Option("--name", help="Sweep name (folder).")] = None,
    organism: Annotated[
        list[str] | None,
        typer.Option("--organism", help="Organism (.org path or example name); repeatable."),
    ] = None,
    robots: Annotated[
        str | None, typer.Option("--robots", help="Robot counts: 10,20,30 or 10:30:5; 0 = Five.")
    ] = None,
    seeds: Annotated[
        str | None, typer.Option("--seeds", help="Seeds: a count (40 = 0..39) or 1,2,3 or 0:39.")
    ] = None,
    algo: Annotated[
        list[str] | None,
        typer.Option(
            "--algo", help="NAME[:K=V,...], a|b varies, e.g. astar:heuristic=euclid|manhattan."
        ),
    ] = None,
    start: Annotated[
        str | None,
        typer.Option("--start", help="Start layouts, comma list: DAM random, lines; A* vertical, "
                     "horizontal, random."),
    ] = None,
    seed_at: Annotated[
        str | None, typer.Option("--seed-at", help="DAM seed places, comma list; a group's "
                                 "places X,Y;X,Y, alternatives split by '|'.")
    ] = None,
    at: Annotated[str | None, typer.Option("--at", help="A* goal cells X,Y;X,Y.")] = None,
    rotate: Annotated[
        str | None, typer.Option("--rotate", help="A* rotations, comma list.")
    ] = None,
    from_org: Annotated[
        str | None, typer.Option("--from", help="Reconfigure from these organisms, comma list.")
    ] = None,
    run_timeout: Annotated[
        float | None,
        typer.Option("--run-timeout", help="Wall seconds per run: the former stops itself "
                     "just before, a timeout with its statistics; a run still going then is "
                     "cut off (then: timeout)."),
    ] = None,
) -> None:
    """Run a sweep; each finished run is one row of SWEEP/results.csv at once.

    Exit status 1 if any run crashed; every run's options are checked before any runs.

    Example: shapec sweep --preset dam-starts --workers 2
    """
    from shapec.experiments import presets
    from shapec.experiments.spec_file import load_spec
    from shapec.experiments.spec_flags import AxisFlags, apply_flags

    if list_presets:
        _print_presets()
        return
    if spec_file is not None and preset is not None:
        raise OptionError("--preset", "give a SPEC file or a --preset, not both")
    from shapec import ranges

    if workers is not None:
        workers = ranges.workers("--workers", workers)
    if run_timeout is not None:
        run_timeout = ranges.seconds("--run-timeout", run_timeout)
    if cluster is not None and workers is not None:
        raise OptionError("--workers", "not used with --cluster (the cluster has its workers)")
    if spec_file is not None:
        from shapec.shipped import resolve_file

        spec_file = resolve_file(spec_file, (".toml",))
    base = spec_file.parent if spec_file is not None else Path.cwd()
    spec = load_spec(spec_file) if spec_file is not None else None
    if preset is not None:
        spec = presets.load_preset(preset)
    placement = {
        k: v
        for k, v in (("start", start), ("seed_at", seed_at), ("at", at), ("rotate", rotate),
                     ("from", from_org))
        if v is not None
    }  # fmt: skip
    flags = AxisFlags(
        name=name, organisms=organism, robots=robots, seeds=seeds, algos=algo,
        placement=placement, run_timeout=run_timeout,
    )  # fmt: skip
    spec = apply_flags(spec, flags, Path.cwd() if spec is None else base)
    out_dir = out if out is not None else DEFAULT_SWEEPS_DIR / spec.name
    if dry_run:
        _dry_run(spec, out_dir, record)
        return
    from shapec.cli.progress import check_mode

    mode = "off" if quiet else check_mode("--progress", progress)
    summary = _run(spec, out_dir, workers, cluster, record, retry_failed, mode)
    report_note = ""
    if not no_report:
        from shapec.experiments.report import write_report

        report_note = f"; report {write_report(out_dir, out_dir)}"
    counts = ", ".join(f"{n} {s}" for s, n in sorted(summary.counts.items())) or "nothing new"
    typer.echo(
        f"sweep done: {summary.total} runs, {summary.skipped} already done, "
        f"{counts}; table {summary.table}{report_note}"
    )
    crashed = summary.counts.get("crashed", 0)
    if crashed:
        lost = (f"; {summary.lost} of them lost by the cluster (a scheduler or worker lost): "
                "the same command runs those again") if summary.lost else ""  # fmt: skip
        typer.echo(
            f"error: {crashed} run{'s' if crashed > 1 else ''} crashed (see the error column "
            f"of {summary.table}; --retry-failed runs them again{lost})",
            err=True,
        )
        raise typer.Exit(1)


def _run(
    spec: SweepSpec,
    out_dir: Path,
    workers: int | None,
    cluster: str | None,
    record: bool,
    retry_failed: bool,
    mode: str,
) -> SweepSummary:
    from shapec.cli.progress import RunCounter
    from shapec.experiments.sweep import run_sweep

    if mode == "off":
        return run_sweep(spec, out_dir, workers=workers, cluster=cluster, record=record,
                         retry_failed=retry_failed)  # fmt: skip
    with RunCounter(spec.name, mode) as counter:
        return run_sweep(spec, out_dir, workers=workers, cluster=cluster, record=record,
                         retry_failed=retry_failed, on_start=counter.start,
                         on_row=counter.row)  # fmt: skip


def _dry_run(spec: SweepSpec, out_dir: Path, record: bool) -> None:
    from shapec.experiments.checks import check_runs
    from shapec.experiments.spec import iter_runs
    from shapec.experiments.table import read_rows

    check_runs(iter_runs(spec), record)  # the same checks as a real sweep: it would refuse these
    table = out_dir / "results.csv"
    done = {r["key"] for r in read_rows(table)} if table.is_file() else set()
    total = finished = 0
    for run in iter_runs(spec):  # streamed: a long seed list is never held
        mark = "done" if run.key in done else "todo"
        total += 1
        finished += run.key in done
        typer.echo(f"{mark}  {run.key}  {run.algo_label}  placement={dict(run.placement)}")
    typer.echo(f"{total} runs, {finished} done, into {table}")


def _print_presets() -> None:
    from shapec.experiments.presets import load_preset, preset_names

    for preset_name in preset_names():
        typer.echo(f"{preset_name:20s} {load_preset(preset_name).description}")


def register(app: typer.Typer) -> None:
    app.command("sweep")(sweep)
