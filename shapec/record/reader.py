"""Reading a shapec recording (``.rrd``) back into a ``Playback``, from the recording alone.

Knows the entity layouts of ``shapec.record.paths``: physics runs of a few robots (one entity
per robot, moved by transforms, states logged when they change), physics runs of big swarms
(every robot in one entity: centres, class ids and headings, one row a sample) and grid plans
(all robots as one entity of squares per step). Raises ``ShapecError`` for a file that is not
a shapec recording.
"""

from __future__ import annotations

from collections import defaultdict
from pathlib import Path
from typing import Any

import numpy as np

from shapec.errors import ShapecError
from shapec.record import paths, style
from shapec.record.playback import Marks, Organism, Playback, Rgb

_ROBOT_PREFIX = f"/{paths.ROBOTS}/"


def read_playback(path: Path) -> Playback:
    """The run recorded in ``path``: static shapes, robots per sample, series."""
    from rerun.chunk import RrdReader

    try:
        chunks = list(RrdReader(path).stream())
    except (RuntimeError, ValueError, OSError) as err:
        raise ShapecError(f"error: {path}: not a rerun recording ({err})") from None
    static: dict[str, dict[str, Any]] = defaultdict(dict)
    timed: dict[str, list[Any]] = defaultdict(list)
    for chunk in chunks:
        batch = chunk.to_record_batch()
        if chunk.is_static:
            row = batch.to_pylist()[-1]
            static[chunk.entity_path].update({k: v for k, v in row.items() if v is not None})
        else:
            timed[chunk.entity_path].append(batch)
    names, colours = _states(static.get(f"/{paths.ARENA}", {}))
    title = (static.get("/__properties", {}).get("RecordingInfo:name") or [path.stem])[0]
    swarm = _concat(timed.get(f"/{paths.ROBOTS}", []), paths.SIM_TIME, "Points2D:positions")
    if any(_robot_id(p) is not None for p in timed):
        run = _physics(timed, static, title, names, colours)
    elif swarm:
        run = _swarm(swarm, title, names, colours)
    elif f"/{paths.ROBOTS}" in timed:
        run = _grid(timed, static, title, names, colours)
    else:
        raise ShapecError(f"error: {path}: no robots in this recording (not a shapec run?)")
    run.walls = _strips(static.get(f"/{paths.BOUNDS}", {}))
    run.obstacles = _strips(static.get(f"/{paths.OBSTACLES}", {}))
    run.obstacle_cells = _image_cells(static.get(f"/{paths.OBSTACLES}", {}))
    goal = static.get(f"/{paths.GOAL_CELLS}", {})
    run.goal_cells = _strips(goal) or _boxes(goal)
    run.goal_outline = _strips(static.get(f"/{paths.GOAL_OUTLINE}", {}))
    run.series = _series(timed, run.timeline)
    frames = static.get(f"/{paths.ORGANISMS}", {})
    names = frames.get("LineStrips2D:labels") or []
    run.organisms = [Organism(str(n), f) for n, f in zip(names, _strips(frames), strict=False)]
    run.vacancies = _marks(timed.get(f"/{paths.VACANCIES}", []), run.timeline, "LineStrips2D")
    run.refilled = _marks(timed.get(f"/{paths.REFILLED}", []), run.timeline, "Points2D")
    run.dropped = _marks(timed.get(f"/{paths.DROPPED}", []), run.timeline, "LineStrips2D")
    return run


def _marks(batches: list[Any], timeline: str, archetype: str) -> Marks | None:
    """Timed shapes of one entity (strips, or points as (1, 2) arrays) with their labels."""
    column = f"{archetype}:strips" if archetype == "LineStrips2D" else f"{archetype}:positions"
    rows = _concat(batches, timeline, column)
    if not rows:
        return None
    at: list[int] = []
    shapes: list[list[np.ndarray]] = []
    labels: list[list[str]] = []
    for b in rows:
        t = _times(b, timeline)
        values = b.column(column).to_pylist()
        names = (b.column(f"{archetype}:labels").to_pylist()
                 if f"{archetype}:labels" in b.schema.names else [None] * len(t))  # fmt: skip
        for k in range(len(t)):
            at.append(int(t[k]))
            shapes.append([np.asarray(v, dtype=np.float64).reshape(-1, 2) for v in values[k] or []])
            labels.append([str(n) for n in names[k] or []])
    order = np.argsort(at, kind="stable")
    scale = 1e9 if timeline == paths.SIM_TIME else 1.0
    return Marks(np.asarray(at, dtype=np.float64)[order] / scale,
                 [shapes[k] for k in order], [labels[k] for k in order])  # fmt: skip


def _robot_id(entity: str) -> int | None:
    """Robot i's own entity (``.../robots/i``, not its label child) -> i."""
    rest = entity[len(_ROBOT_PREFIX):] if entity.startswith(_ROBOT_PREFIX) else ""
    return int(rest) if rest.isdigit() else None


def _states(arena: dict[str, Any]) -> tuple[list[str], list[Rgb]]:
    """State names and colours from the arena's annotation context, by class id."""
    context = (arena.get("AnnotationContext:context") or [[]])[0]
    infos = sorted((c["class_description"]["info"] for c in context), key=lambda i: i["id"])
    names = [i["label"] or str(i["id"]) for i in infos]
    colours = [_rgb(i["color"]) for i in infos]
    return names, colours


def _rgb(packed: int | None) -> Rgb:
    value = int(packed or 0x808080FF)
    return (value >> 24) & 255, (value >> 16) & 255, (value >> 8) & 255


def _times(batch: Any, timeline: str) -> np.ndarray:
    import pyarrow as pa

    return np.asarray(batch.column(timeline).cast(pa.int64()).to_numpy(zero_copy_only=False))


def _flat(batch: Any, column: str, width: int) -> tuple[np.ndarray, np.ndarray]:
    """A list<fixed_size_list<float>[width]> column: values (m, width) and row offsets."""
    col = batch.column(column)
    offsets = np.asarray(col.offsets.to_numpy(zero_copy_only=False), dtype=np.int64)
    values = np.asarray(col.flatten().flatten().to_numpy(zero_copy_only=False), dtype=np.float64)
    return values.reshape(-1, width), offsets


def _concat(batches: list[Any], timeline: str, column: str) -> list[Any]:
    return [b for b in batches if timeline in b.schema.names and column in b.schema.names]


def _physics(
    timed: dict[str, list[Any]],
    static: dict[str, dict[str, Any]],
    title: str,
    names: list[str],
    colours: list[Rgb],
) -> Playback:
    timeline = paths.SIM_TIME
    ids = sorted(i for p in timed if (i := _robot_id(p)) is not None)
    times: np.ndarray | None = None
    xy: list[np.ndarray] = []
    heading: list[np.ndarray] = []
    states: list[np.ndarray] = []
    labels: list[str] = []
    for i in ids:
        entity = f"{_ROBOT_PREFIX}{i}"
        batches = timed[entity]
        moves = _concat(batches, timeline, "Transform3D:translation")
        t = np.concatenate([_times(b, timeline) for b in moves])
        order = np.argsort(t, kind="stable")
        trans = np.concatenate([_flat(b, "Transform3D:translation", 3)[0] for b in moves])[order]
        quat = np.concatenate([_flat(b, "Transform3D:quaternion", 4)[0] for b in moves])[order]
        t = t[order]
        if times is None:
            times = t
        elif len(t) != len(times) or np.any(t != times):
            raise ShapecError(f"error: robot {i} is sampled at other times than robot {ids[0]}")
        xy.append(trans[:, :2])
        heading.append(2.0 * np.arctan2(quat[:, 2], quat[:, 3]))
        states.append(_forward_fill(batches, timeline, "LineStrips2D:class_ids", times))
        labels.append(((static.get(entity, {}).get("LineStrips2D:labels")) or [str(i)])[0])
    assert times is not None
    return Playback(
        title=title, timeline=timeline, times=times / 1e9,
        xy=np.stack(xy, axis=1), heading=np.stack(heading, axis=1),
        states=np.stack(states, axis=1), state_names=names, state_colours=colours, labels=labels,
    )  # fmt: skip


def _swarm(batches: list[Any], title: str, names: list[str], colours: list[Rgb]) -> Playback:
    """A big swarm's physics run: every robot in one entity, one row of N robots a sample."""
    timeline = paths.SIM_TIME
    t = np.concatenate([_times(b, timeline) for b in batches])
    xy = np.concatenate([_flat(b, "Points2D:positions", 2)[0] for b in batches])
    ids = np.concatenate([_values(b, "Points2D:class_ids") for b in batches])
    heading = np.concatenate([_values(b, paths.HEADING) for b in batches])
    steps = len(t)
    robots = len(xy) // steps if steps else 0
    if steps == 0 or len(xy) != steps * robots or len(ids) != len(xy) or len(heading) != len(xy):
        raise ShapecError("error: the swarm's rows do not hold the same robots at every sample")
    order = np.argsort(t, kind="stable")
    return Playback(
        title=title, timeline=timeline, times=t[order] / 1e9,
        xy=xy.reshape(steps, robots, 2)[order], heading=heading.reshape(steps, robots)[order],
        states=ids.reshape(steps, robots)[order].astype(np.int64), state_names=names,
        state_colours=colours, labels=[str(i) for i in range(robots)],
    )  # fmt: skip


def _values(batch: Any, column: str) -> np.ndarray:
    """A list<scalar> column's values, all rows flattened."""
    col = batch.column(column)
    return np.asarray(col.flatten().to_numpy(zero_copy_only=False))


def _forward_fill(batches: list[Any], timeline: str, column: str, times: np.ndarray) -> np.ndarray:
    """A value logged only when it changes, at every one of ``times`` (0 before the first)."""
    rows = _concat(batches, timeline, column)
    if not rows:
        return np.zeros(len(times), dtype=np.int64)
    at = np.concatenate([_times(b, timeline) for b in rows])
    values = np.concatenate(
        [np.asarray([v[0] if v else 0 for v in b.column(column).to_pylist()]) for b in rows]
    )
    order = np.argsort(at, kind="stable")
    at, values = at[order], values[order]
    k = np.searchsorted(at, times, side="right") - 1
    return np.where(k >= 0, values[np.clip(k, 0, None)], 0).astype(np.int64)


def _grid(
    timed: dict[str, list[Any]],
    static: dict[str, dict[str, Any]],
    title: str,
    names: list[str],
    colours: list[Rgb],
) -> Playback:
    timeline = paths.STEP
    entity = f"/{paths.ROBOTS}"
    rows = _concat(timed[entity], timeline, "LineStrips2D:strips")
    steps: list[int] = []
    centres: list[np.ndarray] = []
    classes: list[np.ndarray] = []
    for b in rows:
        t = _times(b, timeline)
        strips = b.column("LineStrips2D:strips").to_pylist()
        ids = b.column("LineStrips2D:class_ids").to_pylist()
        for k in range(len(t)):
            squares = np.asarray(strips[k], dtype=np.float64)  # (N, 5, 2) closed squares
            steps.append(int(t[k]))
            centres.append(squares[:, :4].mean(axis=1))
            classes.append(np.asarray(ids[k] or [0] * len(squares), dtype=np.int64))
    order = np.argsort(steps, kind="stable")
    labels = list(static.get(entity, {}).get("LineStrips2D:labels") or [])
    return Playback(
        title=title, timeline=timeline, times=np.asarray(steps, dtype=np.float64)[order],
        xy=np.stack(centres)[order], heading=None, states=np.stack(classes)[order],
        state_names=names, state_colours=colours, labels=labels,
    )  # fmt: skip


def _strips(row: dict[str, Any]) -> list[np.ndarray]:
    strips = row.get("LineStrips2D:strips") or []
    return [np.asarray(s, dtype=np.float64).reshape(-1, 2) for s in strips]


def _boxes(row: dict[str, Any]) -> list[np.ndarray]:
    """Boxes2D as closed outlines."""
    centres = np.asarray(row.get("Boxes2D:centers") or [], dtype=np.float64).reshape(-1, 2)
    if not len(centres):
        return []
    halves = np.asarray(row.get("Boxes2D:half_sizes") or [[0.5, 0.5]], dtype=np.float64)
    halves = np.broadcast_to(halves.reshape(-1, 2), centres.shape)
    corners = np.array([[-1, -1], [1, -1], [1, 1], [-1, 1], [-1, -1]], dtype=np.float64)
    return [c + corners * h for c, h in zip(centres, halves, strict=True)]


def _image_cells(row: dict[str, Any]) -> np.ndarray | None:
    """The blocked cells of a grid map's image (pixels other than the free-cell colour)."""
    buffer, fmt = row.get("Image:buffer"), row.get("Image:format")
    if not buffer or not fmt:
        return None
    w, h = int(fmt[0]["width"]), int(fmt[0]["height"])
    image = np.asarray(buffer[0], dtype=np.uint8).reshape(h, w, -1)[:, :, :3]
    blocked = np.any(image != np.asarray(style.FREE_CELL, dtype=np.uint8), axis=2)
    ys, xs = np.nonzero(blocked)
    return np.stack([xs, ys], axis=1).astype(np.float64)


def _series(timed: dict[str, list[Any]], timeline: str) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """Every single-valued scalar series on the run's timeline, by entity name below series/."""
    out: dict[str, tuple[np.ndarray, np.ndarray]] = {}
    prefix = f"/{paths.SERIES}/"
    for entity, batches in timed.items():
        if not entity.startswith(prefix):
            continue
        rows = _concat(batches, timeline, "Scalars:scalars")
        if not rows:
            continue
        t = np.concatenate([_times(b, timeline) for b in rows])
        lists = [v for b in rows for v in b.column("Scalars:scalars").to_pylist()]
        if any(len(v or []) != 1 for v in lists):
            continue  # multi-line series (robots per state): the render counts states itself
        y = np.asarray([v[0] for v in lists], dtype=np.float64)
        order = np.argsort(t, kind="stable")
        scale = 1e9 if timeline == paths.SIM_TIME else 1.0
        out[entity[len(prefix):]] = (t[order] / scale, y[order])
    return out
