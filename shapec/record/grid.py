"""Logging a grid plan (``GridTrace``, the A* former) on the ``step`` timeline.

Cell (x, y) is drawn as a unit square centred on the point (x, y), in the same y-up frame as
the organism's lattice, so a placed goal cluster looks like the organism it came from. Blocked
cells are one RGBA image (cheap for big MovingAI maps); robots are squares coloured by whether
they wait, move, or stand on a goal cell; the search's own series go on the ``expansions``
timeline.
"""

from __future__ import annotations

import numpy as np
import rerun as rr

from shapec.record import geometry, paths, style
from shapec.record.stream import (
    EXPANSIONS,
    STEP,
    WALL_CLOCK_SERIES,
    log_id_labels,
    log_series,
    log_state_counts,
    state_counts,
)
from shapec.trace import GridTrace

WAITING, MOVING, ON_GOAL = range(len(style.GRID_STATES))
DRAW_MAP, DRAW_GOAL, DRAW_PATH, DRAW_TRAIL, DRAW_ROBOT = -10.0, 10.0, 20.0, 25.0, 40.0
DRAW_LABEL = 60.0
ROBOT_HALF = 0.42


def check(trace: GridTrace) -> None:
    """Raise ValueError when a grid trace's arrays do not fit together (a former's bug)."""
    if trace.paths.ndim != 3 or trace.paths.shape[2] != 2 or trace.paths.shape[0] == 0:
        raise ValueError(f"GridTrace.paths must be (steps + 1, N, 2), got {trace.paths.shape}")
    obstacles = np.asarray(trace.obstacles).reshape(-1, 2)
    cells = np.concatenate([trace.paths.reshape(-1, 2), obstacles])
    if len(cells) and (
        cells.min() < 0 or cells[:, 0].max() >= trace.width or cells[:, 1].max() >= trace.height
    ):
        raise ValueError(f"GridTrace cells must lie in the {trace.width} x {trace.height} map")


def grid_states(trace: GridTrace) -> np.ndarray:
    """(steps + 1, N) class ids: on a goal cell, else moving (changed cell this step), else
    waiting."""
    path = trace.paths
    states = np.full(path.shape[:2], WAITING, dtype=np.uint16)
    states[1:][np.any(path[1:] != path[:-1], axis=2)] = MOVING
    if trace.goal_cells:
        goal = np.zeros((trace.height, trace.width), dtype=bool)
        gx, gy = np.asarray(trace.goal_cells, dtype=np.int64).reshape(-1, 2).T
        goal[gy, gx] = True
        states[goal[path[..., 1], path[..., 0]]] = ON_GOAL
    return states


def log_grid(rec: rr.RecordingStream, trace: GridTrace) -> None:
    """Everything a grid plan shows: map, goal, plan paths, robots, trails, series."""
    check(trace)
    rec.log(paths.ARENA, style.annotation_context(style.GRID_STATES), static=True)
    rec.log(paths.WORLD, rr.Transform3D(scale=[1.0, -1.0, 1.0]), static=True)
    log_map(rec, trace)
    log_goal(rec, trace)
    log_plan_paths(rec, trace)
    states = grid_states(trace)
    log_robots(rec, trace, states)
    steps = np.arange(len(trace.paths))
    colours = style.state_colours(style.GRID_STATES)
    counts = state_counts(states, len(style.GRID_STATES))
    log_state_counts(rec, STEP, steps, counts, style.GRID_STATES, colours)
    # Modules in place per step: the viewer's "Modules docked" plot, as for a DAM run (the
    # search's own series are on the ``expansions`` timeline, which a replay does not follow).
    log_series(rec, paths.series("modules_docked"), STEP, steps, counts[:, ON_GOAL])
    for name, (x, y) in sorted(trace.search_series.items()):
        if name not in WALL_CLOCK_SERIES:  # reproducible recordings: no wall-clock series
            log_series(rec, paths.search(name), EXPANSIONS, np.asarray(x), np.asarray(y))


def log_map(rec: rr.RecordingStream, trace: GridTrace) -> None:
    """The map's border and its blocked cells as an image under the flipped world (static)."""
    w, h = trace.width, trace.height
    border = rr.LineStrips2D(
        [geometry.rectangle(-0.5, -0.5, w - 0.5, h - 0.5)], colors=style.WALL, radii=0.05
    )
    rec.log(paths.BOUNDS, border, static=True)
    obstacles = np.asarray(trace.obstacles, dtype=np.int64).reshape(-1, 2)
    if not len(obstacles):
        return
    # Image row r covers [r, r + 1]; shifting by half a cell centres pixel (x, y) on (x, y).
    # Opaque: the 2D view draws fully transparent pixels black, so free cells get a colour.
    image = np.empty((h, w, 3), dtype=np.uint8)
    image[:] = style.FREE_CELL
    image[obstacles[:, 1], obstacles[:, 0]] = style.OBSTACLE
    rec.log(paths.OBSTACLES, rr.Transform3D(translation=[-0.5, -0.5, 0.0]), static=True)
    rec.log(paths.OBSTACLES, rr.Image(image, color_model="RGB", draw_order=DRAW_MAP), static=True)


def log_goal(rec: rr.RecordingStream, trace: GridTrace) -> None:
    """The goal cells as boxes and the goal cluster's outline (static)."""
    if not trace.goal_cells:
        return
    cells = np.asarray(trace.goal_cells, dtype=np.float32).reshape(-1, 2)
    rec.log(
        paths.GOAL_CELLS,
        rr.Boxes2D(
            centers=cells,
            half_sizes=[0.5, 0.5],
            colors=style.GOAL_CELL,
            radii=0.03,
            draw_order=DRAW_GOAL,
        ),
        static=True,
    )
    outline = geometry.cell_edges(map(tuple, cells.astype(int)))
    rec.log(
        paths.GOAL_OUTLINE,
        rr.LineStrips2D(list(outline), colors=style.GOAL_OUTLINE, radii=0.07, draw_order=DRAW_GOAL),
        static=True,
    )


def log_plan_paths(rec: rr.RecordingStream, trace: GridTrace) -> None:
    """Each robot's whole planned path through the cells (static); robots that never move
    have none."""
    strips = []
    for i in range(trace.paths.shape[1]):
        cells = trace.paths[:, i]
        keep = np.concatenate([[True], np.any(cells[1:] != cells[:-1], axis=1)])
        if keep.sum() > 1:
            strips.append(cells[keep].astype(np.float32))
    if strips:
        rec.log(
            paths.PLAN_PATHS,
            rr.LineStrips2D(
                strips, colors=style.PLAN_PATH, radii=style.PATH_LINE, draw_order=DRAW_PATH
            ),
            static=True,
        )


def log_robots(rec: rr.RecordingStream, trace: GridTrace, states: np.ndarray) -> None:
    """Robots as squares per step, their ids (``log_labels``), and their trail of cell centres
    up to the cursor. Squares are line strips, not ``Boxes2D``, which lose their labels under the
    world's y-flip."""
    steps, robots = states.shape
    step = STEP.column(np.arange(steps))
    centres = trace.paths.reshape(-1, 2).astype(np.float32)
    square = geometry.rectangle(-ROBOT_HALF, -ROBOT_HALF, ROBOT_HALF, ROBOT_HALF)
    rec.log(
        paths.ROBOTS,
        rr.LineStrips2D.from_fields(
            radii=style.ROBOT_LINE, show_labels=False, draw_order=DRAW_ROBOT
        ),
        static=True,
    )
    rec.send_columns(
        paths.ROBOTS,
        indexes=[step],
        columns=rr.LineStrips2D.columns(
            strips=centres[:, None, :] + square[None, :, :], class_ids=states.reshape(-1)
        ).partition(np.full(steps, robots)),
    )
    log_labels(rec, trace, states)
    rec.log(
        paths.TRAILS,
        rr.Points2D.from_fields(
            radii=style.TRAIL_DOT * 2, show_labels=False, draw_order=DRAW_TRAIL
        ),
        static=True,
    )
    rec.send_columns(
        paths.TRAILS,
        indexes=[step],
        columns=rr.Points2D.columns(positions=centres, class_ids=states.reshape(-1)).partition(
            np.full(steps, robots)
        ),
    )


def log_labels(rec: rr.RecordingStream, trace: GridTrace, states: np.ndarray) -> None:
    """Robot ids as white labels at the robots' cells: every robot's up to
    ``style.LABEL_LIMIT`` robots, else only those standing on a goal cell."""
    steps, robots = states.shape
    shown = np.ones(states.shape, dtype=bool) if robots <= style.LABEL_LIMIT else states == ON_GOAL
    log_id_labels(rec, STEP.column(np.arange(steps)), trace.paths, shown, DRAW_LABEL)
