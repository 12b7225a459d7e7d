"""Check every run of a sweep before any of them starts: options, placements, organisms.

Each registered algorithm names a checker (``Algorithm.checker``, ``"module:function"``,
called as ``check(run, record=...)``: whether the sweep records its runs) that
builds what its run function would build (configuration, faults, problem) without running,
so a bad option is one error at ``--dry-run`` or before the first file is written, not a
``crashed`` row per run. Runs that differ only in their seed are checked once.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable, Iterable
from typing import Any

from shapec.errors import ShapecError
from shapec.experiments.algorithms import lookup
from shapec.experiments.spec import RunSpec
from shapec.experiments.spec_file import SpecError

#: How many distinct problems an error lists before it stops.
SHOWN = 10


def _checker(run: RunSpec) -> Callable[..., Any] | None:
    algo = lookup(run.algo)
    if algo is None or algo.runner != run.runner or algo.checker is None:
        return None  # a custom runner checks what it likes, when it runs
    module, _, attr = algo.checker.partition(":")
    return getattr(importlib.import_module(module), attr)


def problem(run: RunSpec, record: bool = False) -> str | None:
    """What is wrong with ``run``'s options (None: nothing); ``record``: whether the sweep
    records its runs (a run's memory check counts the recording only then)."""
    check = _checker(run)
    if check is None:
        return None
    try:
        check(run, record=record)
    except ShapecError as err:
        return str(err).splitlines()[0].removeprefix("error: ")
    except (ValueError, TypeError, KeyError, OSError) as err:  # what the run would crash with
        return f"{type(err).__name__}: {err}"
    return None


def check_runs(runs: Iterable[RunSpec], record: bool = False) -> int:
    """Check the runs (streamed; ``record``: the sweep records them); return how many; raise
    one ``SpecError`` listing problems."""
    seen: set[str] = set()
    problems: dict[str, str] = {}  # message -> first run label
    n = 0
    for run in runs:
        n += 1
        identity = run.identity()
        identity.pop("seed")
        key = repr((run.runner, run.organism_path, sorted(identity.items(), key=str)))
        if key in seen:
            continue
        seen.add(key)
        message = problem(run, record)
        if message is not None and message not in problems:
            where = [run.organism_name, run.algo_label]
            where += [f"robots={run.robots}"] if run.robots is not None else []
            where += [f"placement={dict(run.placement)}"] if run.placement else []
            problems[message] = " ".join(where)
    if len(problems) == 1:
        ((message, where),) = problems.items()
        raise SpecError(f"error: {where}: {message} (nothing was run)")
    if problems:
        lines = [f"  {where}: {msg}" for msg, where in list(problems.items())[:SHOWN]]
        more = len(problems) - SHOWN
        if more > 0:
            lines.append(f"  ... and {more} more")
        raise SpecError(
            f"error: {len(problems)} problems in the sweep's runs; nothing was run:\n"
            + "\n".join(lines)
        )
    return n
