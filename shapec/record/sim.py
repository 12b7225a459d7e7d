"""Logging a physics run (``SimTrace``) on the ``sim_time`` timeline, column by column.

Up to ``BATCH_ABOVE`` robots each robot is one entity: a static outline with a nose and an id
label, moved by a per-sample ``Transform3D`` and coloured by a class id that is only logged
when its state changes (about 30 bytes a robot a sample, one ``send_columns`` call per robot
and kind of data), with every robot's centre as a trail. A bigger swarm is one entity,
``paths.ROBOTS``: every robot's centre as a disc of the robot's size, its state as the class
id and its heading as a ``heading`` value, all robots of a sample in one row (14 bytes a robot
a sample, three columns for the whole run); no trails (a fog at that size; the render draws
its own), and the docked modules' ids are logged only when the set of them changes.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import rerun as rr

from shapec.record import geometry, paths, style
from shapec.record.stream import (
    SIM_TIME,
    log_id_labels,
    log_series,
    log_state_counts,
    state_counts,
)
from shapec.trace import SimTrace

#: States in which a robot's approach path is over: it docked, or it gave up and flocks again.
SETTLED_STATES = frozenset({"inorganism", "organism", "docked", "seed", "flocking"})

#: States of a robot that is part of the organism (its id is shown in the organism view).
DOCKED_STATES = frozenset({"inorganism", "organism", "docked", "seed"})

DRAW_GOAL, DRAW_PATH, DRAW_TRAIL, DRAW_ROBOT, DRAW_TARGET = 10.0, 20.0, 25.0, 40.0, 50.0
DRAW_LABEL = 60.0

#: Above this many robots the run's robots are one entity of batched columns (``log_swarm``).
BATCH_ABOVE = 1000


def batched(robots: int) -> bool:
    """Whether a run of ``robots`` robots is recorded as one entity (``log_swarm``)."""
    return robots > BATCH_ABOVE


def check(trace: SimTrace) -> None:
    """Raise ValueError when the arrays of a trace do not fit together (a former's bug)."""
    steps = len(trace.times)
    if steps == 0:
        raise ValueError("SimTrace has no samples")
    if trace.poses.ndim != 3 or trace.poses.shape[0] != steps or trace.poses.shape[2] != 3:
        raise ValueError(f"SimTrace.poses must be (T={steps}, N, 3), got {trace.poses.shape}")
    robots = trace.poses.shape[1]
    if trace.states.shape != (steps, robots):
        raise ValueError(f"SimTrace.states must be ({steps}, {robots}), got {trace.states.shape}")
    if trace.states.size and not 0 <= trace.states.min() <= trace.states.max() < len(
        trace.state_names
    ):
        raise ValueError("SimTrace.states holds an index outside state_names")
    if trace.recruit_target is not None and trace.recruit_target.shape != (steps, 2):
        raise ValueError(f"SimTrace.recruit_target must be ({steps}, 2)")
    for name, values in trace.series.items():
        if np.shape(values) != (steps,):
            raise ValueError(f"SimTrace.series[{name!r}] must have one value per sample")


def log_sim(rec: rr.RecordingStream, trace: SimTrace) -> None:
    """Everything a physics run shows: arena, goal, robots, trails, paths, target, series."""
    check(trace)
    rec.log(paths.ARENA, style.annotation_context(trace.state_names), static=True)
    rec.log(paths.WORLD, rr.Transform3D(scale=[1.0, -1.0, 1.0]), static=True)
    log_arena(rec, trace)
    log_goal(rec, trace)
    if batched(trace.poses.shape[1]):
        log_swarm(rec, trace)
    else:
        log_robots(rec, trace)
        log_trails(rec, trace)
    log_approach_paths(rec, trace)
    log_recruit_target(rec, trace)
    names = trace.state_names
    counts = state_counts(trace.states, len(names))
    log_state_counts(rec, SIM_TIME, trace.times, counts, names, style.state_colours(names))
    for name, values in sorted(trace.series.items()):
        if not repeats_state_count(name, np.asarray(values), names, counts):
            log_series(rec, paths.series(name), SIM_TIME, trace.times, np.asarray(values))


def repeats_state_count(
    name: str, values: np.ndarray, names: list[str], counts: np.ndarray
) -> bool:
    """Whether a former's series ``state/<State>`` holds exactly the robots-per-state count
    already plotted (in the state's colour), so plotting it again would only add clutter."""
    state = name.removeprefix("state/")
    if state == name or state not in names:
        return False
    return bool(np.array_equal(values, counts[:, names.index(state)]))


def log_arena(rec: rr.RecordingStream, trace: SimTrace) -> None:
    """The arena's walls and the obstacle polygons (static)."""
    w, h = trace.arena
    walls = rr.LineStrips2D(
        [geometry.rectangle(0.0, 0.0, w, h)], colors=style.WALL, radii=style.WALL_LINE
    )
    rec.log(paths.BOUNDS, walls, static=True)
    if trace.obstacles:
        strips = [geometry.closed(p) for p in trace.obstacles]
        rec.log(
            paths.OBSTACLES,
            rr.LineStrips2D(strips, colors=style.OBSTACLE, radii=style.WALL_LINE),
            static=True,
        )


def log_goal(rec: rr.RecordingStream, trace: SimTrace) -> None:
    """The goal cells (each facing its module's heading) and the organism's outline (static)."""
    if not trace.goal_cells:
        return
    centres = np.asarray(trace.goal_cells, dtype=np.float64).reshape(-1, 2)
    squares = geometry.goal_squares(centres, trace.goal_headings)
    rec.log(
        paths.GOAL_CELLS,
        rr.LineStrips2D(
            list(squares), colors=style.GOAL_CELL, radii=style.PATH_LINE, draw_order=DRAW_GOAL
        ),
        static=True,
    )
    outline = geometry.goal_outline(centres, trace.goal_headings)
    rec.log(
        paths.GOAL_OUTLINE,
        rr.LineStrips2D(
            list(outline), colors=style.GOAL_OUTLINE, radii=style.WALL_LINE, draw_order=DRAW_GOAL
        ),
        static=True,
    )


def state_changes(states: np.ndarray) -> np.ndarray:
    """Indices of the samples where a robot's state differs from the sample before (and 0)."""
    changed = np.flatnonzero(states[1:] != states[:-1]) + 1
    return np.concatenate([[0], changed])


def docked_mask(trace: SimTrace) -> np.ndarray:
    """(T, N) where a robot is part of the organism (``DOCKED_STATES``)."""
    docked = [k for k, n in enumerate(trace.state_names) if style.normalise(n) in DOCKED_STATES]
    return np.isin(trace.states, docked)


def labelled(trace: SimTrace) -> np.ndarray:
    """(T, N) where a robot's id is shown: everywhere up to ``style.LABEL_LIMIT`` robots, else
    only on docked modules (in the organism view only; ``shapec.record.blueprint``)."""
    if trace.poses.shape[1] <= style.LABEL_LIMIT:
        return np.ones(trace.states.shape, dtype=bool)
    return docked_mask(trace)


def log_robots(rec: rr.RecordingStream, trace: SimTrace) -> None:
    """Per robot: a static outline, its pose per sample and its state when it changes; then
    the ids of the ``labelled`` robots (``log_labels``)."""
    time = SIM_TIME.column(trace.times)
    shown = labelled(trace)
    for i in range(trace.poses.shape[1]):
        entity = paths.robot(i)
        outline = rr.LineStrips2D(  # no label: the id is the child's, the state is the colour
            [geometry.ROBOT_OUTLINE], radii=style.ROBOT_LINE, show_labels=False,
            draw_order=DRAW_ROBOT,
        )  # fmt: skip
        rec.log(entity, outline, static=True)
        # A fresh array per robot: rerun may read the buffer after send_columns returns, so
        # reusing one buffer for all robots moved some robots onto others' poses.
        translations = np.zeros((len(trace.times), 3), dtype=np.float32)
        translations[:, :2] = trace.poses[:, i, :2]
        rec.send_columns(
            entity,
            indexes=[time],
            columns=rr.Transform3D.columns(
                translation=translations,
                quaternion=geometry.z_quaternions(trace.poses[:, i, 2]),
            ),
        )
        changes = state_changes(trace.states[:, i])
        rec.send_columns(
            entity,
            indexes=[SIM_TIME.column(trace.times[changes])],
            columns=rr.LineStrips2D.columns(class_ids=trace.states[changes, i].astype(np.uint16)),
        )
    log_labels(rec, trace, shown)


def log_swarm(rec: rr.RecordingStream, trace: SimTrace) -> None:
    """All robots as one entity (``paths.ROBOTS``), one row a sample: centres as discs of the
    robot's size, states as class ids, headings as the ``paths.HEADING`` value; then the labels of
    the docked modules, logged where that set changes."""
    steps, robots = trace.states.shape
    rec.log(
        paths.ROBOTS,
        rr.Points2D.from_fields(radii=0.5, show_labels=False, draw_order=DRAW_ROBOT),
        static=True,
    )
    sizes = np.full(steps, robots)
    columns = [
        *rr.Points2D.columns(
            positions=trace.poses[:, :, :2].reshape(-1, 2).astype(np.float32),
            class_ids=trace.states.reshape(-1).astype(np.uint16),
        ).partition(sizes),
        *rr.AnyValues.columns(**{paths.HEADING: _rows(trace.poses[:, :, 2], np.float32)}),
    ]
    rec.send_columns(paths.ROBOTS, indexes=[SIM_TIME.column(trace.times)], columns=columns)
    shown = labelled(trace)
    rows = np.concatenate([[0], np.flatnonzero(np.any(shown[1:] != shown[:-1], axis=1)) + 1])
    log_id_labels(
        rec, SIM_TIME.column(trace.times[rows]), trace.poses[rows, :, :2], shown[rows],
        DRAW_LABEL, trace.goal_cells, docked_mask(trace)[rows], module_ids(trace),
    )  # fmt: skip


def _rows(values: np.ndarray, dtype: type) -> Any:
    """(T, N) values as an arrow list array of T rows of N (rerun's AnyValues converts a
    numpy column value by value in Python: minutes for a big swarm's run)."""
    import pyarrow as pa

    steps, robots = values.shape
    offsets = pa.array(np.arange(steps + 1, dtype=np.int32) * robots, type=pa.int32())
    return pa.ListArray.from_arrays(offsets, pa.array(values.reshape(-1).astype(dtype)))


def log_labels(rec: rr.RecordingStream, trace: SimTrace, shown: np.ndarray) -> None:
    """The ids of the ``shown`` robots as white labels at their positions, per sample: one
    entity, so a view can leave all labels out (the arena of a big swarm)."""
    log_id_labels(rec, SIM_TIME.column(trace.times), trace.poses[:, :, :2], shown, DRAW_LABEL,
                  trace.goal_cells, docked_mask(trace), module_ids(trace))  # fmt: skip


def module_ids(trace: SimTrace) -> list[int] | None:
    """Several organisms: each goal cell's module id within its own organism (as ``shapec
    show`` numbers that organism's modules and the events name them); one: None (its index)."""
    if not trace.organisms:
        return None
    return [k - p.first for p in trace.organisms for k in range(p.first, p.end)]


def log_trails(rec: rr.RecordingStream, trace: SimTrace) -> None:
    """Every robot's centre per sample; the blueprint shows all of them up to the cursor."""
    steps, robots = trace.states.shape
    # No labels: every dot would otherwise carry its state's name.
    dots = rr.Points2D.from_fields(radii=style.TRAIL_DOT, show_labels=False, draw_order=DRAW_TRAIL)
    rec.log(paths.TRAILS, dots, static=True)
    rec.send_columns(
        paths.TRAILS,
        indexes=[SIM_TIME.column(trace.times)],
        columns=rr.Points2D.columns(
            positions=trace.poses[:, :, :2].reshape(-1, 2).astype(np.float32),
            class_ids=trace.states.reshape(-1).astype(np.uint16),
        ).partition(np.full(steps, robots)),
    )


def approach_rows(
    trace: SimTrace, robot: int, plans: list[tuple[float, np.ndarray]]
) -> list[tuple[float, np.ndarray | None]]:
    """A robot's path rows in time order: each plan, then a clearing row (None) when the robot
    next settles (docks or flocks again) before its following plan."""
    settled = np.isin(
        trace.states[:, robot],
        [k for k, n in enumerate(trace.state_names) if style.normalise(n) in SETTLED_STATES],
    )
    entered = trace.times[np.flatnonzero(settled[1:] & ~settled[:-1]) + 1]
    rows: list[tuple[float, np.ndarray | None]] = []
    plans = sorted(plans, key=lambda p: p[0])
    for k, (t, waypoints) in enumerate(plans):
        rows.append((t, waypoints))
        later = entered[entered > t]
        next_plan = plans[k + 1][0] if k + 1 < len(plans) else np.inf
        if len(later) and later[0] < next_plan:
            rows.append((float(later[0]), None))
    return rows


def log_approach_paths(rec: rr.RecordingStream, trace: SimTrace) -> None:
    """Each robot's planned approach path, shown from planning until it settles or replans."""
    by_robot: dict[int, list[tuple[float, np.ndarray]]] = {}
    for t, robot, waypoints in trace.approach_paths:
        pts = np.asarray(waypoints, dtype=np.float32).reshape(-1, 2)
        by_robot.setdefault(int(robot), []).append((float(t), pts))
    for robot, plans in sorted(by_robot.items()):
        rows = approach_rows(trace, robot, plans)
        entity = paths.approach(robot)
        style_only = rr.LineStrips2D.from_fields(
            colors=style.APPROACH_PATH, radii=style.PATH_LINE, draw_order=DRAW_PATH
        )
        rec.log(entity, style_only, static=True)
        rec.send_columns(
            entity,
            indexes=[SIM_TIME.column([t for t, _ in rows])],
            columns=rr.LineStrips2D.columns(strips=[p for _, p in rows if p is not None]).partition(
                [0 if p is None else 1 for _, p in rows]
            ),
        )


def target_changes(target: np.ndarray) -> np.ndarray:
    """Sample indices where the recruit target appears, moves or disappears (and 0)."""
    gone = np.isnan(target).any(axis=1)
    same = (gone[1:] & gone[:-1]) | (
        ~gone[1:] & ~gone[:-1] & np.all(target[1:] == target[:-1], axis=1)
    )
    return np.concatenate([[0], np.flatnonzero(~same) + 1])


def log_recruit_target(rec: rr.RecordingStream, trace: SimTrace) -> None:
    """The recruit target of the moment as a black cross; nothing while nobody is recruited."""
    if trace.recruit_target is None:
        return
    target = np.asarray(trace.recruit_target, dtype=np.float64)
    rows = target_changes(target)
    present = ~np.isnan(target[rows]).any(axis=1)
    strokes = [s for k in rows[present] for s in geometry.cross(target[k])]
    rec.log(
        paths.RECRUIT_TARGET,
        rr.LineStrips2D.from_fields(
            colors=style.BLACK, radii=style.TARGET_LINE, draw_order=DRAW_TARGET
        ),
        static=True,
    )
    rec.send_columns(
        paths.RECRUIT_TARGET,
        indexes=[SIM_TIME.column(trace.times[rows])],
        columns=rr.LineStrips2D.columns(strips=strokes).partition(np.where(present, 2, 0)),
    )
