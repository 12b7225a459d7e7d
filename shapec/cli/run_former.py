"""What ``shapec form`` does once its options are parsed: one run of a former, end to end.

Check the options against the chosen former, load the task, prepare and form it with a
progress display, write the run folder (summary.json, the former's files, the recording),
print the summary and return the exit code of the shared table (``shapec.formers.base``).
"""

from __future__ import annotations

import json
import sys
from pathlib import Path
from typing import Any

from shapec import ranges
from shapec.errors import OptionError
from shapec.formers import registry
from shapec.formers.base import EXIT_OK, FormResult, Status, deadline_for
from shapec.formers.options import OptionSpec, build, timeout_kind


def run_form(values: dict[str, Any], flags: dict) -> int:
    """One ``shapec form`` invocation; returns its exit code."""
    algo = values["algo"]
    registry.entry(algo)
    check_foreign(algo, values, flags)
    if values["list_params"] or values["list_faults"]:
        return _listings(algo, values)
    if not values["file"]:
        raise OptionError("FILE", "missing: the organism source file to form")
    if len(values["file"]) > 1 and not registry.entry(algo).several:
        raise OptionError("FILE", f"--algo {algo} forms one organism at a time; give one FILE "
                          f"(several: --algo {' or '.join(registry.several())})")  # fmt: skip
    values["seed"] = ranges.seed("--seed", values["seed"])
    if values["no_record"] and values["record"] is not None:
        raise OptionError("--record", "cannot be combined with --no-record")
    if values["robots"] is not None:  # DAM: 0 = rule Five; A* checks its own count
        values["robots"] = ranges.robots("--robots", values["robots"])
    if values.get("params"):  # a flag and its --param: which one wins?
        given = {name for name in ("robots", *flags) if values.get(name) is not None}
        registry.check_conflicts(algo, list(values["params"]), given)
    cls = registry.options_type(algo)
    options = build(cls, {name: values.get(name) for name in _fields(flags, algo)})
    return _run(algo, options, values)


def _fields(flags: dict, algo: str) -> list[str]:
    return [name for name, (_, owners) in flags.items() if algo in owners]


def _run(algo: str, options: Any, values: dict[str, Any]) -> int:
    import numpy as np

    from shapec.formers.task import load_task
    from shapec.runs import check_target
    from shapec.shipped import resolve_file

    former = registry.get(algo)
    files = [resolve_file(f, (".org",)) for f in values["file"]]  # example names work anywhere
    for key, suffix in (("from_file", ".org"), ("map_file", ".map")):
        if values[key] is not None:
            values[key] = resolve_file(values[key], (suffix,))
    task = load_task(files[0], from_file=values["from_file"], map_file=values["map_file"],
                     robots=values["robots"], seed=values["seed"],
                     order=getattr(options, "order", "written"), also=files[1:],
                     record=not values["no_record"])  # fmt: skip
    rng = np.random.default_rng(values["seed"])
    problem = former.prepare(task, options, rng)
    for line in registry.warnings(algo, task, problem, options):
        print(line, file=sys.stderr)
    if values["record"] is not None:  # refused before the run, not after it
        check_target(values["record"], values["force"], "recording file")
    deadline = deadline_for(options)
    mode = progress_mode(values)
    if mode == "off":
        result = former.form(problem, options, deadline, rng)
    else:
        result = _with_progress(former, problem, options, deadline, rng, _name(task), mode)
    # which clock --timeout counted, from its declaration (simulated or wall seconds)
    result.statistics["timeout_kind"] = timeout_kind(type(options))
    _write_folder(result, algo, task, values)
    if values["json_out"]:
        print(json.dumps(result.statistics))
    else:
        print(former.text(result, options))
        print(f"statistics: {result.statistics['out_dir']}")
        if result.statistics.get("recording"):
            print(f"recording: {result.statistics['recording']}")
    return _exit(result)


def _name(task: Any) -> str:
    """The run's name: the organism's, or every organism's joined by '+'."""
    return "+".join(o.name for o in task.organisms)


def progress_mode(values: dict[str, Any]) -> str:
    """--progress, turned off by --quiet and --json (stdout and stderr stay clean)."""
    from shapec.cli.progress import check_mode

    mode = check_mode("--progress", values.get("progress") or "auto")
    return "off" if values["quiet"] or values["json_out"] else mode


def _write_folder(result: FormResult, algo: str, task: Any, values: dict[str, Any]) -> None:
    """runs/<shape>-<algo>-s<seed>/: the recording, the former's own files, summary.json last
    (the folder's mark of completeness). A write that fails takes the new folder with it."""
    import shutil

    from shapec.runs import SUMMARY, atomic_write_text, incomplete_runs, new_run_dir, slug

    name = _name(task)
    parent = values["out_dir"] if values["out_dir"] is not None else Path("runs")
    folder = new_run_dir(parent, f"{name}-{algo}-s{values['seed']}")
    try:
        recording = None
        if not values["no_record"] and result.trace is not None and result.info is not None:
            from shapec.record import record_run

            path = values["record"] or folder / f"{slug(name)}.rrd"
            recording = str(record_run(result.trace, result.info, Path(path),
                                       force=values["force"]))  # fmt: skip
        result.statistics["recording"] = recording
        result.statistics["out_dir"] = str(folder)
        registry.get(algo).write_outputs(result, folder)
        if not (folder / SUMMARY).exists():
            atomic_write_text(folder / SUMMARY, json.dumps(result.statistics, indent=1) + "\n")
    except BaseException:
        shutil.rmtree(folder, ignore_errors=True)  # ours, just made: nothing half-written stays
        raise
    stale = [p for p in incomplete_runs(parent) if p != folder]
    if stale:
        shown = ", ".join(p.name for p in stale[:3]) + (", ..." if len(stale) > 3 else "")
        print(f"note: {len(stale)} incomplete run folder(s) in {parent} (no {SUMMARY}: {shown}); "
              f"shapec runs clean {parent} removes them", file=sys.stderr)  # fmt: skip


def _exit(result: FormResult) -> int:
    if not result.verdict.valid:
        for problem in result.verdict.problems:
            print(f"error: invalid run: {problem}", file=sys.stderr)
    elif result.status is Status.INFEASIBLE:
        print(f"error: infeasible: {result.message}", file=sys.stderr)
    elif result.status is not Status.FORMED and not result.statistics.get("out_dir"):
        print(f"error: {result.status.value}: {result.message}", file=sys.stderr)
    return result.exit_code


def _with_progress(
    former: Any, problem: Any, options: Any, deadline: Any, rng: Any, shape: str, mode: str
) -> FormResult:
    """Form with the progress display: docked modules (DAM) or robots at goal (A*)."""
    from shapec.cli.progress import live_progress

    grid = getattr(problem, "grid", None)
    robots = getattr(grid, "n", None)  # A*: the robot count; DAM reports its own total
    with live_progress(mode, f"{former.name} {shape}", robots) as show:
        return former.form(problem, options, deadline, rng, show)


def _listings(algo: str, values: dict[str, Any]) -> int:
    flag, kind = ("--list-params", "params") if values["list_params"] else ("--list-faults",
                                                                              "faults")
    rows = registry.listing(algo, kind, flag)
    width = max(len(r[0]) for r in rows)
    for name, default, text in rows:
        print(f"{name:<{width}}  {default:>10}  {text}")
    return EXIT_OK


def _given(spec: OptionSpec, value: Any) -> bool:
    """Whether the user gave a flag (flags and repeatable options default to off / empty)."""
    if spec.kind is bool or spec.kind is list:
        return bool(value)
    return value is not None


def check_foreign(algo: str, values: dict[str, Any], flags: dict) -> None:
    """Refuse a flag that belongs to other formers only: ``--recruit applies to --algo dam``."""
    for name, (spec, owners) in flags.items():
        if algo not in owners and _given(spec, values.get(name)):
            where = " or ".join(f"--algo {o}" for o in owners)
            raise OptionError(spec.flag, f"applies to {where}, not --algo {algo}")
