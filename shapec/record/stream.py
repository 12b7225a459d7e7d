"""A deterministic rerun recording stream saved atomically, and the parts both run kinds log.

Determinism: the recording id is a uuid5 of the run's canonical parameters; times are integer
nanoseconds or steps; log time and log tick are off and no wall-clock properties are sent, so
the same run gives the same recording content (``rerun rrd compare --unordered`` agrees; the
bytes differ, since rerun stamps chunk ids).
"""

from __future__ import annotations

import json
import os
import uuid
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import rerun as rr
import rerun.blueprint as rrb

from shapec.record import paths
from shapec.record.watchdog import SinkWatchdog, recording_failure
from shapec.runs import check_target, follow, publish, temp_beside
from shapec.trace import Event, RunInfo

APPLICATION_ID = "shapec"
_ID_NAMESPACE = uuid.uuid5(uuid.NAMESPACE_URL, "shapec/recording")


def _jsonable(obj: object) -> Any:
    """JSON form of the few non-JSON types a configuration may hold."""
    if isinstance(obj, Path):
        return str(obj)
    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    if isinstance(obj, set | frozenset):
        return sorted(obj, key=repr)
    raise TypeError(f"configuration value {obj!r} ({type(obj).__name__}) is not JSON-serialisable")


def canonical_json(obj: object, *, indent: int | None = None) -> str:
    """Key-sorted JSON: equal values give equal text."""
    separators = (",", ":") if indent is None else (",", ": ")
    return json.dumps(obj, sort_keys=True, indent=indent, separators=separators, default=_jsonable)


def recording_id(info: RunInfo) -> str:
    """The recording id of a run: a uuid5 of its algorithm, organism, seed and configuration."""
    key = {"algo": info.algo, "organism": info.organism, "seed": info.seed, "config": info.config}
    return str(uuid.uuid5(_ID_NAMESPACE, canonical_json(key)))


@dataclass(frozen=True)
class Timeline:
    """A named timeline and how its values are stored (durations in ns, or sequence numbers)."""

    name: str
    seconds: bool  # True: values are seconds, stored as integer nanoseconds

    def ticks(self, values: Sequence[float] | np.ndarray) -> np.ndarray:
        """Values as the integers rerun stores (nanoseconds or steps)."""
        arr = np.asarray(values, dtype=np.float64)
        return np.rint(arr * 1e9 if self.seconds else arr).astype(np.int64)

    def column(self, values: Sequence[float] | np.ndarray) -> rr.TimeColumn:
        """A time column for ``send_columns``."""
        ticks = self.ticks(values)
        if self.seconds:
            return rr.TimeColumn(self.name, duration=ticks.astype("timedelta64[ns]"))
        return rr.TimeColumn(self.name, sequence=ticks)


SIM_TIME = Timeline(paths.SIM_TIME, seconds=True)
STEP = Timeline(paths.STEP, seconds=False)
EXPANSIONS = Timeline(paths.EXPANSIONS, seconds=False)


@contextmanager
def saved_recording(
    info: RunInfo, out: Path, blueprint: rrb.Blueprint, *, force: bool = False
) -> Iterator[rr.RecordingStream]:
    """A recording stream whose content lands in ``out`` when the block ends without error.

    The stream writes to a temporary file beside ``out``, closed with its footer and renamed
    over ``out`` at the end; on an error the temporary file is removed and ``out`` untouched.
    A write that fails inside rerun (a full disk) is one line, never a hang (``SinkWatchdog``).
    """
    out = follow(out)
    check_target(out, force, "recording file")
    fd, tmp = temp_beside(out)  # kept open (so locked: runs clean leaves it) until the end
    rec = rr.RecordingStream(APPLICATION_ID, recording_id=recording_id(info), send_properties=False)
    rec.set_log_time_enabled(False)
    rec.set_log_tick_enabled(False)
    with SinkWatchdog(tmp, out) as dog:
        try:
            with dog.call():
                rec.save(tmp, default_blueprint=blueprint)
            rec.send_recording_start_time_nanos(0)
            rec.send_recording_name(f"{info.organism} {info.algo} seed {info.seed}")
            yield rec
            with dog.call():
                rec.disconnect()  # flushes and writes the footer rerun rrd verify wants
            _check_complete(tmp, out)
            publish(tmp, out, force=force)  # exclusive without force
        except BaseException:
            with dog.call():
                rec.disconnect()
            raise
        finally:
            tmp.unlink(missing_ok=True)
            os.close(fd)


def _check_complete(tmp: Path, out: Path) -> None:
    """Refuse a recording rerun could not finish: its sink reports no write error (a full disk
    leaves a truncated file without the footer), so the file's end is checked."""
    err = recording_failure(tmp, out)
    if err is not None:
        raise err


#: Wall-clock measurements formers report (statistics keys, series names). They differ between
#: two runs of the same seed, so recordings, whose content must be reproducible, leave them
#: out; the run's statistics files keep them.
WALL_CLOCK_KEYS = frozenset({"plan_time_s", "wall_s", "wall_time_s"})
WALL_CLOCK_SERIES = frozenset({"search/time_s"})


def without_wall_clock(value: Any) -> tuple[Any, list[str]]:
    """``value`` with every ``WALL_CLOCK_KEYS`` entry of its dicts removed, and their names."""
    if not isinstance(value, dict):
        return value, []
    kept: dict[str, Any] = {}
    dropped: list[str] = []
    for key, item in value.items():
        if key in WALL_CLOCK_KEYS:
            dropped.append(str(key))
            continue
        kept[key], inner = without_wall_clock(item)
        dropped += [f"{key}.{name}" for name in inner]
    return kept, dropped


def log_documents(
    rec: rr.RecordingStream, info: RunInfo, timeline: Timeline | None = None, end: float = 0.0
) -> None:
    """The run's configuration and compiled plan (static), and its final statistics.

    On a ``timeline`` the statistics appear at the run's ``end``, with a note saying so before
    it, so the viewer never shows final figures at a time when the run had not reached them.
    """
    rec.log(paths.CONFIG, _json_document(info.config), static=True)
    plan = info.plan_text or "(no compiled plan was given for this run)"
    rec.log(paths.PLAN, rr.TextDocument(plan, media_type=rr.MediaType.TEXT), static=True)
    stats, dropped = without_wall_clock(info.statistics)
    note = (
        f"\n\nWall-clock figures ({', '.join(dropped)}) are in the run's statistics files, "
        "not in the recording, so that the same seed gives the same recording."
        if dropped
        else ""
    )
    document = _json_document(stats, note)
    if timeline is None:
        rec.log(paths.STATISTICS, document, static=True)
        return
    when = f"{end:g} s" if timeline.seconds else f"step {end:g}"
    pending = rr.TextDocument(
        f"The run's final statistics appear at its end ({timeline.name} {when}); until then "
        "the plots show how it went.",
        media_type=rr.MediaType.MARKDOWN,
    )
    for at, doc in ((0.0, pending), (end, document)):
        rec.set_time(timeline.name, **_time_kwargs(timeline, at))
        rec.log(paths.STATISTICS, doc)
    rec.reset_time()


def _time_kwargs(timeline: Timeline, value: float) -> dict[str, Any]:
    tick = int(timeline.ticks([value])[0])
    if timeline.seconds:
        return {"duration": np.timedelta64(tick, "ns")}
    return {"sequence": tick}


def _json_document(value: object, note: str = "") -> rr.TextDocument:
    body = canonical_json(value, indent=2)
    return rr.TextDocument(f"```json\n{body}\n```{note}", media_type=rr.MediaType.MARKDOWN)


def event_line(event: Event, organisms: Sequence[str] = ()) -> str:
    """The text log line of an event: its kind, the organism (of a several-organism run,
    named in ``organisms``) and the robot it concerns, its text."""
    who = [f"robot {event.robot}"] if event.robot is not None else []
    if event.organism is not None and 0 <= event.organism < len(organisms):
        who.insert(0, organisms[event.organism])
    tag = f" [{', '.join(who)}]" if who else ""
    return f"{event.kind}{tag}: {event.text}"


def log_events(rec: rr.RecordingStream, events: Sequence[Event], timeline: Timeline,
               organisms: Sequence[str] = ()) -> None:  # fmt: skip
    """Every event as one text log row at its time, in one columnar send (each line naming
    its organism, of ``organisms``, when the run has several)."""
    if not events:
        return
    ordered = sorted(events, key=lambda e: e.time)  # stable: same-time events keep their order
    rec.send_columns(
        paths.EVENTS,
        indexes=[timeline.column([e.time for e in ordered])],
        columns=rr.TextLog.columns(
            text=[event_line(e, organisms) for e in ordered],
            level=[e.level.upper() for e in ordered],
        ),
    )


def log_series(
    rec: rr.RecordingStream,
    entity: str,
    timeline: Timeline,
    x: np.ndarray,
    y: np.ndarray,
) -> None:
    """One scalar series: value ``y[k]`` at time ``x[k]``."""
    xs, ys = np.asarray(x), np.asarray(y, dtype=np.float64)
    if xs.shape != ys.shape or xs.ndim != 1:
        raise ValueError(f"series {entity}: x {xs.shape} and y {ys.shape} must be equal 1-D shapes")
    if len(xs):
        rec.send_columns(
            entity, indexes=[timeline.column(xs)], columns=rr.Scalars.columns(scalars=ys)
        )


def state_counts(states: np.ndarray, k: int) -> np.ndarray:
    """(T, k) how many robots are in each of ``k`` states at every sample of ``states`` (T, N)."""
    steps = states.shape[0]
    flat = (states.astype(np.int64) + k * np.arange(steps)[:, None]).ravel()
    return np.bincount(flat, minlength=steps * k).reshape(steps, k).astype(np.float64)


def log_state_counts(
    rec: rr.RecordingStream,
    timeline: Timeline,
    times: np.ndarray,
    counts: np.ndarray,
    names: Sequence[str],
    colours: Sequence[tuple[int, int, int]],
) -> None:
    """Robots per state at every sample: one multi-line series named after the states, with
    only the states some robot was in (a legend of states that never occur only hides data)."""
    used = np.flatnonzero(counts.any(axis=0))
    counts = counts[:, used]
    names = [names[i] for i in used]
    colours = [colours[i] for i in used]
    steps, k = counts.shape
    rec.log(paths.ROBOTS_PER_STATE, rr.SeriesLines(names=list(names), colors=colours), static=True)
    rec.send_columns(
        paths.ROBOTS_PER_STATE,
        indexes=[timeline.column(times)],
        columns=rr.Scalars.columns(scalars=counts.ravel()).partition(np.full(steps, k)),
    )


def module_labels(
    ids: np.ndarray, points: np.ndarray, docked: np.ndarray,
    goal_cells: list[tuple[float, float]], module_ids: Sequence[int] | None = None,
) -> list[str]:
    """Robot ids as label texts, a ``docked`` robot's followed by the module id (``m3``, as
    ``shapec show`` numbers the modules) of the goal cell its centre is on: goal cell k's
    is ``module_ids[k]`` (several organisms: the id within its own organism), else k."""
    if not goal_cells or not docked.any():
        return [str(i) for i in ids]
    from scipy.spatial import cKDTree

    tree = cKDTree(np.asarray(goal_cells, dtype=float))
    dist, cell = tree.query(points, distance_upper_bound=0.3)
    on_cell = docked & np.isfinite(dist)
    name = list(module_ids) if module_ids is not None else list(range(len(goal_cells)))
    return [f"{i} m{name[c]}" if on else str(i)
            for i, on, c in zip(ids, on_cell, cell, strict=True)]  # fmt: skip


def log_id_labels(
    rec: rr.RecordingStream, index: Any, positions: np.ndarray, shown: np.ndarray, order: float,
    goal_cells: list[tuple[float, float]] | None = None, docked: np.ndarray | None = None,
    module_ids: Sequence[int] | None = None,
) -> None:
    """Robot ids as white labels at ``positions`` (steps, robots, 2) where ``shown``
    (steps, robots) holds, per step of the ``index`` time column, a robot ``docked`` (steps,
    robots) with its module id beside (``module_labels``): one entity, so a view can leave all
    labels out (the arena of a big swarm)."""
    from shapec.record import style

    ids = np.broadcast_to(np.arange(shown.shape[1]), shown.shape)[shown]
    on = np.zeros(shown.shape, dtype=bool) if docked is None else docked
    labels = module_labels(ids, positions[shown], on[shown], goal_cells or [], module_ids)
    rec.log(
        paths.ROBOT_LABELS,
        rr.Points2D.from_fields(radii=0.01, colors=style.LABEL, show_labels=True,
                                draw_order=order),
        static=True,
    )
    rec.send_columns(
        paths.ROBOT_LABELS,
        indexes=[index],
        columns=rr.Points2D.columns(
            positions=positions[shown].astype(np.float32), labels=labels
        ).partition(shown.sum(axis=1)),
    )
