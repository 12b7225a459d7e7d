"""Self-repair in a recording: the vacant cells while open, the refilled cells, the dropouts.

A run with drop faults (``dropped`` events) gets three timed entities: each vacancy
(``occupancy.vacancies``: a goal cell that held a module and is empty) as a crimson X in a
square on its cell while it stays open (``paths.VACANCIES``); each cell filled again after a
vacancy as a gold disc under the new module from then on (``paths.REFILLED``); and
each robot that dropped out ringed in crimson and labelled from its drop to the run's end
(``paths.DROPPED``), since it flocks again like any free robot. ``shapec render`` reads all
three back. A run without drops logs none of them.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import rerun as rr

from shapec.record import geometry, paths
from shapec.record.occupancy import REFILLED, VACANT, Vacancy
from shapec.record.stream import Timeline

Rgb = tuple[int, int, int]

#: Half the side of a vacancy's square; the radius of a refilled cell's disc (robot sides).
VACANT_HALF = 0.42
DISC_RADIUS = 0.45
RING_RADIUS = 0.9
LINE = 0.07
DRAW_DISC, DRAW_MARK = 30.0, 55.0


def ring(centre: np.ndarray, radius: float = RING_RADIUS, points: int = 20) -> np.ndarray:
    """A closed circle strip (points + 1, 2) around ``centre``."""
    a = np.linspace(0.0, 2.0 * np.pi, points + 1)
    return (np.stack([np.cos(a), np.sin(a)], axis=1) * radius + centre[:2]).astype(np.float32)


def vacancy_mark(centre: np.ndarray) -> list[np.ndarray]:
    """An X in a square on a vacant cell: three strips."""
    x, y = float(centre[0]), float(centre[1])
    h = VACANT_HALF
    return [geometry.rectangle(x - h, y - h, x + h, y + h), *geometry.cross(centre, 2 * h)]


def log_repairs(
    rec: rr.RecordingStream, goal_cells: Sequence[Sequence[float]], found: list[Vacancy],
    drops: list[tuple[float, int]], timeline: Timeline, times: np.ndarray, xy: np.ndarray,
) -> None:  # fmt: skip
    """The vacancies ``found``, the refilled cells and the robots that dropped (``drops``:
    (time, robot)) of a run sampled at ``times`` with robots at ``xy`` (T, N, 2)."""
    cells = np.asarray(goal_cells, dtype=np.float64).reshape(-1, 2)
    _log_vacancies(rec, cells, found, timeline)
    _log_refilled(rec, cells, found, timeline)
    _log_dropped(rec, drops, timeline, times, xy)


def _style(rec: rr.RecordingStream, entity: str, colour: Rgb, radius: float, order: float,
           *, labels: bool = False) -> None:  # fmt: skip
    """An entity's static colour, line width and draw order (its rows carry only strips)."""
    rec.log(entity, rr.LineStrips2D.from_fields(colors=colour, radii=radius, show_labels=labels,
                                                draw_order=order), static=True)  # fmt: skip


def _log_vacancies(rec: rr.RecordingStream, cells: np.ndarray, found: list[Vacancy],
                   timeline: Timeline) -> None:  # fmt: skip
    at = sorted({v.opened for v in found} | {v.filled for v in found if v.filled is not None})
    if not at:
        return
    _style(rec, paths.VACANCIES, VACANT, LINE, DRAW_MARK)
    strips, sizes = [], []
    for t in at:
        open_now = [v for v in found if v.opened <= t and (v.filled is None or v.filled > t)]
        for v in open_now:
            strips += vacancy_mark(cells[v.cell])
        sizes.append(3 * len(open_now))
    rec.send_columns(paths.VACANCIES, indexes=[timeline.column(at)],
                     columns=rr.LineStrips2D.columns(strips=strips).partition(sizes))  # fmt: skip


def _log_refilled(rec: rr.RecordingStream, cells: np.ndarray, found: list[Vacancy],
                  timeline: Timeline) -> None:  # fmt: skip
    filled = sorted((v.filled, v.cell) for v in found if v.filled is not None)
    if not filled:
        return
    # A filled disc under the new module: its outline (drawn over it) stays its state's colour,
    # and in a packed organism a ring around it would hide under the neighbours' outlines.
    rec.log(paths.REFILLED, rr.Points2D.from_fields(colors=REFILLED, radii=DISC_RADIUS,
            show_labels=False, draw_order=DRAW_DISC), static=True)  # fmt: skip
    at = sorted({t for t, _ in filled})
    points, sizes = [], []
    for t in at:
        done = sorted({c for tf, c in filled if tf <= t})
        points += [cells[c] for c in done]
        sizes.append(len(done))
    columns = rr.Points2D.columns(positions=np.asarray(points, dtype=np.float32)).partition(sizes)
    rec.send_columns(paths.REFILLED, indexes=[timeline.column(at)], columns=columns)


def _log_dropped(rec: rr.RecordingStream, drops: list[tuple[float, int]], timeline: Timeline,
                 times: np.ndarray, xy: np.ndarray) -> None:  # fmt: skip
    """A labelled ring around every robot that has dropped, at every sample since its drop."""
    if not drops:
        return
    drops = sorted(drops)
    first = int(np.searchsorted(times, drops[0][0], side="left"))
    rows = np.arange(first, len(times))
    _style(rec, paths.DROPPED, VACANT, LINE / 2, DRAW_MARK, labels=True)
    strips, names, sizes = [], [], []
    for k in rows:
        gone = [r for t, r in drops if t <= times[k] + 1e-9]
        strips += [ring(xy[k, r]) for r in gone]
        names += [f"{r} dropped" for r in gone]
        sizes.append(len(gone))
    columns = rr.LineStrips2D.columns(strips=strips, labels=names).partition(sizes)
    rec.send_columns(paths.DROPPED, indexes=[timeline.column(times[rows])], columns=columns)
