"""Static obstacles for the world from a MovingAI grid map (``shapec.maps.GridMap``).

Blocked cells become axis-aligned rectangles in arena units (robot side = 1): each cell is a
square of side ``cell_size``, runs of blocked cells in a row are merged, and equal runs in
consecutive rows are merged again, so a map wall is one polygon rather than hundreds (fewer
pymunk shapes, fewer edges for the planner and the sensors).

Orientation: map row 0 is the top line of the file, and the arena's y points up, so row r
spans arena y in [(H - 1 - r) * s, (H - r) * s] for a map of H rows: the map looks the right
way up, as ``shapec.maps`` promises for organisms drawn with row 0 at the top.
"""

from __future__ import annotations

from typing import Protocol

import numpy as np


class _HasBlocked(Protocol):
    blocked: np.ndarray


def _row_runs(row: np.ndarray) -> list[tuple[int, int]]:
    """Half-open column ranges [x0, x1) of consecutive True cells."""
    padded = np.concatenate([[False], row, [False]]).astype(np.int8)
    edges = np.flatnonzero(np.diff(padded))
    return [(int(a), int(b)) for a, b in zip(edges[::2], edges[1::2], strict=True)]


def blocked_rectangles(blocked: np.ndarray) -> list[tuple[int, int, int, int]]:
    """Rectangles (x0, x1, r0, r1), half-open in columns and rows, covering exactly the
    True cells of ``blocked[row, column]``."""
    done: list[tuple[int, int, int, int]] = []
    open_runs: dict[tuple[int, int], int] = {}  # run -> first row it appeared in
    for r in range(blocked.shape[0]):
        runs = set(_row_runs(blocked[r]))
        for run in [k for k in open_runs if k not in runs]:
            done.append((run[0], run[1], open_runs.pop(run), r))
        for run in runs:
            open_runs.setdefault(run, r)
    done.extend((a, b, r0, blocked.shape[0]) for (a, b), r0 in open_runs.items())
    return sorted(done, key=lambda t: (t[2], t[0]))


def map_obstacles(grid: _HasBlocked | np.ndarray, cell_size: float = 1.0) -> list[np.ndarray]:
    """The blocked cells of a grid map as (4, 2) counter-clockwise rectangles in arena units."""
    blocked = np.asarray(getattr(grid, "blocked", grid), dtype=bool)
    if blocked.ndim != 2:
        raise ValueError(f"a grid map must be 2-D, got shape {blocked.shape}")
    rows = blocked.shape[0]
    s = float(cell_size)
    polygons = []
    for x0, x1, r0, r1 in blocked_rectangles(blocked):
        y0, y1 = (rows - r1) * s, (rows - r0) * s
        polygons.append(np.array([[x0 * s, y0], [x1 * s, y0], [x1 * s, y1], [x0 * s, y1]]))
    return polygons


def fit_cell_size(grid: _HasBlocked | np.ndarray, width: float, height: float) -> float:
    """The largest cell size at which the whole map fits into a width x height arena."""
    blocked = np.asarray(getattr(grid, "blocked", grid))
    return min(width / blocked.shape[1], height / blocked.shape[0])
