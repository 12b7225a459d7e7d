"""The recorder entry point: a finished trace in, one ``.rrd`` file out (or nothing at all).

``record_run`` is what the formers' CLI runners call; ``RerunRecorder`` and ``NullRecorder``
give the same call behind one interface, so ``--no-record`` and tests can swap in the null one.
"""

from __future__ import annotations

from pathlib import Path
from typing import Protocol

from shapec.trace import GridTrace, RunInfo, SimTrace


def record_run(
    trace: GridTrace | SimTrace, info: RunInfo, out: Path, *, force: bool = False
) -> Path:
    """Write the recording of a finished run to ``out`` and return ``out``.

    The file appears complete or not at all (temporary file, then rename). Without ``force``
    an existing ``out`` is a ShapecError naming it, and stays untouched.
    """
    # rerun takes ~0.4 s to import: only runs that record pay for it.
    from shapec.record import grid, sim
    from shapec.record.blueprint import default_blueprint
    from shapec.record.stream import SIM_TIME, STEP, log_documents, log_events, saved_recording

    out = Path(out)
    if isinstance(trace, SimTrace):
        w, h = trace.arena
        bp = default_blueprint(SIM_TIME.name, (0.0, 0.0, float(w), float(h)))
        with saved_recording(info, out, bp, force=force) as rec:
            log_documents(rec, info)
            sim.log_sim(rec, trace)
            log_events(rec, trace.events, SIM_TIME)
    elif isinstance(trace, GridTrace):
        bounds = (-0.5, -0.5, trace.width - 0.5, trace.height - 0.5)
        bp = default_blueprint(STEP.name, bounds, search=bool(trace.search_series))
        with saved_recording(info, out, bp, force=force) as rec:
            log_documents(rec, info)
            grid.log_grid(rec, trace)
            log_events(rec, trace.events, STEP)
    else:
        raise TypeError(f"cannot record a {type(trace).__name__}; expected GridTrace or SimTrace")
    return out


class Recorder(Protocol):
    """Something that records a finished run; returns the file written, or None."""

    def record(
        self, trace: GridTrace | SimTrace, info: RunInfo, out: Path, *, force: bool = False
    ) -> Path | None: ...


class RerunRecorder:
    """Records runs as rerun ``.rrd`` files (``record_run``)."""

    def record(
        self, trace: GridTrace | SimTrace, info: RunInfo, out: Path, *, force: bool = False
    ) -> Path | None:
        return record_run(trace, info, out, force=force)


class NullRecorder:
    """Records nothing (``--no-record``); remembers how often it was asked, for tests."""

    def __init__(self) -> None:
        self.calls = 0

    def record(
        self, trace: GridTrace | SimTrace, info: RunInfo, out: Path, *, force: bool = False
    ) -> Path | None:
        self.calls += 1
        return None


def recorder(enabled: bool) -> Recorder:
    """The recorder a CLI runner should use: rerun's, or the null one for ``--no-record``."""
    return RerunRecorder() if enabled else NullRecorder()
