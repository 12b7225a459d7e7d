"""The recorder entry point: a finished trace in, one ``.rrd`` file out (or nothing at all).

``record_run`` is what the formers' CLI runners call; ``RerunRecorder`` and ``NullRecorder``
give the same call behind one interface, so ``--no-record`` and tests can swap in the null one.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any, Protocol

import numpy as np

from shapec.trace import GridTrace, RunInfo, SimTrace


def record_run(
    trace: GridTrace | SimTrace, info: RunInfo, out: Path, *, force: bool = False
) -> Path:
    """Write the recording of a finished run to ``out`` and return ``out``.

    The file appears complete or not at all (temporary file, then rename). Without ``force``
    an existing ``out`` is a ShapecError naming it, and stays untouched.
    """
    # rerun's own log lines (a full disk: a WARN and an ERROR) would come before the one line
    # saved_recording gives; a RUST_LOG the user set still wins.
    os.environ.setdefault("RUST_LOG", "off")
    # rerun takes ~0.4 s to import: only runs that record pay for it.
    from shapec.record import grid, groups, sim
    from shapec.record.blueprint import RunShape, goal_bounds, run_blueprint
    from shapec.record.stream import SIM_TIME, STEP, log_documents, log_events, saved_recording

    out = Path(out)
    names = groups.labels(trace.organisms) if isinstance(trace, SimTrace | GridTrace) else []
    if isinstance(trace, SimTrace):
        w, h = trace.arena
        shape = RunShape(
            SIM_TIME.name, (0.0, 0.0, float(w), float(h)), goal=goal_bounds(trace.goal_cells),
            robots=int(trace.poses.shape[1]), modules=len(trace.goal_cells),
            docked_series="modules_docked" in trace.series,
            organisms=_organisms(names, trace.goal_cells, trace.organisms),
        )  # fmt: skip
        with saved_recording(info, out, run_blueprint(shape), force=force) as rec:
            log_documents(rec, info, SIM_TIME, float(trace.times[-1]))
            sim.log_sim(rec, trace)
            _log_groups_and_repairs(rec, trace)
            log_events(rec, trace.events, SIM_TIME, names)
    elif isinstance(trace, GridTrace):
        shape = RunShape(
            STEP.name, (-0.5, -0.5, trace.width - 0.5, trace.height - 0.5),
            goal=goal_bounds(trace.goal_cells), robots=int(trace.paths.shape[1]),
            modules=len(trace.goal_cells), search=bool(trace.search_series),
            docked_series=bool(trace.goal_cells), other_series=False,
            organisms=_organisms(names, trace.goal_cells, trace.organisms),
        )  # fmt: skip
        with saved_recording(info, out, run_blueprint(shape), force=force) as rec:
            log_documents(rec, info, STEP, float(len(trace.paths) - 1))
            grid.log_grid(rec, trace)
            _log_groups_and_repairs(rec, trace)
            log_events(rec, trace.events, STEP, names)
    else:
        raise TypeError(f"cannot record a {type(trace).__name__}; expected GridTrace or SimTrace")
    return out


def _organisms(names: list[str], goal_cells: list, parts: list) -> tuple:
    """The blueprint's (label, goal bounds) of each organism of a several-organism run."""
    from shapec.record.groups import bounds

    return tuple(zip(names, bounds(goal_cells, parts), strict=True)) if parts else ()


def _log_groups_and_repairs(rec: Any, trace: GridTrace | SimTrace) -> None:
    """Several organisms: each one's frame and docked series (``record.groups``); drop
    faults: the vacancies, refilled cells and dropped robots (``record.repairs``)."""
    from shapec.record import groups, occupancy, repairs
    from shapec.record.stream import SIM_TIME, STEP

    drops = [(e.time, e.robot) for e in trace.events if e.kind == "dropped" and e.robot is not None]
    if not trace.organisms and not drops:
        return
    if isinstance(trace, SimTrace):
        timeline, times, xy = SIM_TIME, trace.times, trace.poses[:, :, :2]
        counted = occupancy.module_mask(trace.states, trace.state_names)
    else:
        timeline, times, xy = STEP, np.arange(len(trace.paths)), trace.paths.astype(np.float64)
        counted = np.ones(trace.paths.shape[:2], dtype=bool)
    held = occupancy.occupancy(trace.goal_cells, xy, counted)
    if trace.organisms:
        groups.log_organisms(rec, trace.goal_cells, trace.organisms, held, timeline, times)
    if drops:
        found = occupancy.vacancies(held, times)
        repairs.log_repairs(rec, trace.goal_cells, found, drops, timeline, times, xy)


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
