"""Run one RunSpec in a worker and turn whatever happens into one results row.

This module imports no former: the run function named by the spec is imported here, in the
worker, when the run starts. A run that raises is a ``crashed`` row, one past its wall limit a
``timeout`` row; neither ever escapes to stop the other runs (KeyboardInterrupt and SystemExit
do escape, so an interrupted sweep stops instead of writing false rows).
"""

from __future__ import annotations

import importlib
import json
import os
import socket
import time
import traceback
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

from shapec.experiments.algorithms import SUCCESS
from shapec.experiments.spec import RunSpec, canonical_json
from shapec.experiments.timeout import RunTimeout, time_limit

Row = dict[str, Any]


@dataclass(frozen=True)
class RunContext:
    """What a run function gets beside its spec."""

    record_path: Path | None  # write the run's recording here; None: record nothing
    seed: int


RunFunction = Callable[[RunSpec, RunContext], Mapping[str, Any]]


def load_runner(target: str) -> RunFunction:
    """Import ``module:function``."""
    module_name, _, attr = target.partition(":")
    module = importlib.import_module(module_name)
    fn = getattr(module, attr, None)
    if not callable(fn):
        raise TypeError(f"{target}: no callable {attr!r} in {module_name}")
    return fn


def base_row(run: RunSpec) -> Row:
    """The columns a row has whatever the outcome: the run's parameters."""
    return {
        "key": run.key,
        "organism": run.organism,
        "modules": run.modules,
        "robots": run.robots,
        "seed": run.seed,
        "algo": run.algo,
        "algo_label": run.algo_label,
        "options": canonical_json(dict(run.options)),
        "placement": canonical_json(dict(run.placement)),
    }


def execute_run(run: RunSpec, record_path: str | None = None) -> Row:
    """Run ``run`` under its wall limit; always returns a row (status ok, crashed or timeout)."""
    started = time.perf_counter()
    row = base_row(run)
    try:
        # Importing the runner's module is the worker's start-up, not the run: a fresh worker
        # process on a loaded machine must not turn a quick run into a timeout row.
        fn = load_runner(run.runner)
        with time_limit(run.run_timeout):
            result = fn(run, RunContext(Path(record_path) if record_path else None, run.seed))
        row.update(_result_columns(result))
    except RunTimeout:
        row.update(status="timeout", error=f"run exceeded its {run.run_timeout:g} s wall limit")
    except Exception as err:
        row.update(status="crashed", error=error_text(err))
    row["wall_run_s"] = round(time.perf_counter() - started, 6)
    row["wall_worker"] = f"{socket.gethostname()}:{os.getpid()}"
    row["wall_finished_at"] = datetime.now(UTC).isoformat(timespec="seconds")
    return row


def crashed_row(run: RunSpec, message: str) -> Row:
    """A row for a run whose worker died (no row came back from it)."""
    row = base_row(run)
    row.update(status="crashed", error=message)
    row["wall_finished_at"] = datetime.now(UTC).isoformat(timespec="seconds")
    return row


def error_text(err: BaseException) -> str:
    """``Type: message (at file:line in function)``, the innermost frame of the traceback."""
    where = ""
    frames = traceback.extract_tb(err.__traceback__)
    if frames:
        f = frames[-1]
        where = f" (at {Path(f.filename).name}:{f.lineno} in {f.name})"
    text = str(err).strip() or "(no message)"
    return f"{type(err).__name__}: {text}{where}"


def _result_columns(result: Mapping[str, Any]) -> Row:
    if not isinstance(result, Mapping) or "status" not in result:
        raise TypeError("a run function must return a mapping with a 'status' entry")
    stats = dict(result)
    status = str(stats.pop("status"))
    completed = stats.pop("completed", status.lower() in SUCCESS)
    recording = stats.pop("recording", None)
    out: Row = {
        "status": "ok",
        "result": status,
        "completed": bool(completed),
        "recording": str(recording) if recording else None,
    }
    for name, value in stats.items():
        out[name] = _scalar(value)
    return out


def _scalar(value: Any) -> Any:
    """Scalars stay; numpy scalars become Python ones; anything else becomes JSON text."""
    if value is None or isinstance(value, str | bool | int | float):
        return value
    item = getattr(value, "item", None)
    if callable(item) and getattr(value, "ndim", 1) == 0:
        return item()
    return json.dumps(value, default=_json_default, separators=(",", ":"))


def _json_default(value: Any) -> Any:
    tolist = getattr(value, "tolist", None)
    if callable(tolist):
        return tolist()
    return str(value)
