"""Several organisms in one recording: a labelled frame around each, and its docked series.

A run that forms several organisms from one swarm (``SimTrace.organisms`` /
``GridTrace.organisms``) gets, besides everything a one-organism run logs, one static strip an
organism around its goal cells (``paths.ORGANISMS``, labelled with its name, in its own colour)
and one series an organism below ``modules_docked`` (``paths.organism_docked``: the modules
holding its goal cells, ``shapec.record.occupancy``), named and coloured like its frame. The
blueprint frames one close-up view on each (``shapec.record.blueprint``); ``shapec render``
reads the frames back for its close-ups. A one-organism run logs none of this.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import rerun as rr

from shapec.record import geometry, paths
from shapec.record.occupancy import ORGANISM_COLOURS
from shapec.record.stream import Timeline, log_series
from shapec.trace import Part

Bounds = tuple[float, float, float, float]
Rgb = tuple[int, int, int]

#: Room between an organism's goal cell centres and its frame, in robot sides (half a cell
#: and a little: the frame clears the modules' outlines).
FRAME_MARGIN = 0.9
FRAME_LINE = 0.05
#: How far above its frame an organism's name stands, in robot sides.
NAME_GAP = 1.4
#: The all-organisms total in the modules-docked plot.
TOTAL: Rgb = (235, 235, 235)
DRAW_FRAME = 12.0


def colour(k: int) -> Rgb:
    return ORGANISM_COLOURS[k % len(ORGANISM_COLOURS)]


def labels(parts: Sequence[Part]) -> list[str]:
    """Each organism's name; two copies of one organism are numbered (``cross 1``, ``cross 3``,
    by their place in the run)."""
    names = [p.name for p in parts]
    return [f"{n} {k + 1}" if names.count(n) > 1 else n for k, n in enumerate(names)]


def bounds(goal_cells: Sequence[Sequence[float]], parts: Sequence[Part]) -> list[Bounds]:
    """(x0, y0, x1, y1) of each organism's goal cell centres."""
    cells = np.asarray(goal_cells, dtype=np.float64).reshape(-1, 2)
    out = []
    for p in parts:
        mine = cells[p.first : p.end]
        (x0, y0), (x1, y1) = mine.min(axis=0), mine.max(axis=0)
        out.append((float(x0), float(y0), float(x1), float(y1)))
    return out


def log_organisms(
    rec: rr.RecordingStream, goal_cells: Sequence[Sequence[float]], parts: Sequence[Part],
    held: np.ndarray, timeline: Timeline, times: np.ndarray,
) -> None:  # fmt: skip
    """Each organism's labelled frame (static) and its modules-docked series; ``held`` (T, M)
    is which goal cells hold a module at each of ``times``."""
    names = labels(parts)
    m = FRAME_MARGIN
    boxes = bounds(goal_cells, parts)
    colours = [colour(k) for k in range(len(parts))]
    frames = [geometry.rectangle(x0 - m, y0 - m, x1 + m, y1 + m) for x0, y0, x1, y1 in boxes]
    rec.log(paths.ORGANISMS, rr.LineStrips2D(frames, labels=names, colors=colours,
            radii=FRAME_LINE, show_labels=False, draw_order=DRAW_FRAME), static=True)  # fmt: skip
    # The name just above its frame's top edge (y up: the world's flip turns it over).
    tops = [((x0 + x1) / 2, y1 + m + NAME_GAP) for x0, _y0, x1, y1 in boxes]
    rec.log(paths.ORGANISM_NAMES, rr.Points2D(tops, labels=names, colors=colours, radii=0.01,
            show_labels=True, draw_order=DRAW_FRAME), static=True)  # fmt: skip
    rec.log(paths.series("modules_docked"), rr.SeriesLines(names=["all organisms"], colors=TOTAL),
            static=True)  # fmt: skip
    for k, (part, name) in enumerate(zip(parts, names, strict=True)):
        entity = paths.organism_docked(k)
        rec.log(entity, rr.SeriesLines(names=[name], colors=colour(k)), static=True)
        log_series(rec, entity, timeline, times, held[:, part.first : part.end].sum(axis=1))
