"""Shapes the recorder draws, computed with numpy: robot outlines, goal outlines, markers.

Pure geometry, no rerun: every function returns arrays in world units (robot side = 1).
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence

import numpy as np

#: A robot's outline in its own frame (front along +x): from the centre to the middle of the
#: front edge (the nose), then once around the square back to the front's middle.
ROBOT_OUTLINE = np.array(
    [[0.0, 0.0], [0.5, 0.0], [0.5, 0.5], [-0.5, 0.5], [-0.5, -0.5], [0.5, -0.5], [0.5, 0.0]],
    dtype=np.float32,
)

# Lattice neighbour offsets and the corners of the edge shared with each, for a unit cell at
# the origin: an edge is drawn where the neighbour is not in the set.
_EDGES = (
    ((1, 0), ((0.5, -0.5), (0.5, 0.5))),
    ((-1, 0), ((-0.5, -0.5), (-0.5, 0.5))),
    ((0, 1), ((-0.5, 0.5), (0.5, 0.5))),
    ((0, -1), ((-0.5, -0.5), (0.5, -0.5))),
)

#: How far (in cells) a goal cell may lie off the organism's lattice before the outline
#: falls back to drawing every cell on its own.
_LATTICE_TOLERANCE = 0.05


def rotate(points: np.ndarray, angle: float) -> np.ndarray:
    """Points (..., 2) rotated counter-clockwise by ``angle`` radians about the origin."""
    c, s = np.cos(angle), np.sin(angle)
    x, y = points[..., 0], points[..., 1]
    return np.stack([c * x - s * y, s * x + c * y], axis=-1)


def oriented_squares(centres: np.ndarray, headings: np.ndarray) -> np.ndarray:
    """Outlines (k, 7, 2) of unit squares with a nose, centred at ``centres`` and facing
    ``headings`` (radians from +x)."""
    c = np.cos(headings)[:, None]
    s = np.sin(headings)[:, None]
    x, y = ROBOT_OUTLINE[:, 0], ROBOT_OUTLINE[:, 1]
    pts = np.stack([c * x - s * y, s * x + c * y], axis=-1)
    return (pts + centres[:, None, :]).astype(np.float32)


def z_quaternions(angles: np.ndarray) -> np.ndarray:
    """Quaternions (..., 4) in xyzw order for rotations of ``angles`` radians about +z."""
    half = np.asarray(angles, dtype=np.float64) / 2.0
    zeros = np.zeros_like(half)
    return np.stack([zeros, zeros, np.sin(half), np.cos(half)], axis=-1).astype(np.float32)


def cell_edges(cells: Iterable[tuple[int, int]]) -> np.ndarray:
    """The boundary of a union of unit cells centred at integer points: segments (m, 2, 2).

    Shared edges are left out, so the result is the outline of the whole shape, holes included.
    """
    occupied = {(int(x), int(y)) for x, y in cells}
    segments = [
        [(x + ax, y + ay), (x + bx, y + by)]
        for x, y in sorted(occupied)
        for (dx, dy), ((ax, ay), (bx, by)) in _EDGES
        if (x + dx, y + dy) not in occupied
    ]
    return np.asarray(segments, dtype=np.float32).reshape(-1, 2, 2)


def goal_outline(centres: np.ndarray, headings: Sequence[float]) -> np.ndarray:
    """Outline segments (m, 2, 2) of an organism whose cells sit at world ``centres``.

    The organism's lattice is taken from its first cell and heading; a cell that does not fit
    that lattice (a shape not built square) is outlined on its own, so nothing is hidden.
    """
    if len(centres) == 0:
        return np.zeros((0, 2, 2), dtype=np.float32)
    origin = centres[0]
    angle = float(headings[0]) if len(headings) else 0.0
    local = rotate(centres - origin, -angle)
    lattice = np.rint(local)
    if np.abs(local - lattice).max() > _LATTICE_TOLERANCE:
        unit = cell_edges([(0, 0)])
        turns = _headings(headings, centres)
        segs = [rotate(unit, h) + c for c, h in zip(centres, turns, strict=True)]
        return np.concatenate(segs).astype(np.float32)
    edges = cell_edges(map(tuple, lattice.astype(int)))
    return (rotate(edges, angle) + origin).astype(np.float32)


def _headings(headings: Sequence[float], centres: np.ndarray) -> list[float]:
    """One heading per centre: the given ones, padded with 0."""
    out = [float(h) for h in headings[: len(centres)]]
    return out + [0.0] * (len(centres) - len(out))


def goal_squares(centres: np.ndarray, headings: Sequence[float]) -> np.ndarray:
    """Outlines (k, 7, 2) of the goal cells, each facing its module's heading."""
    return oriented_squares(
        np.asarray(centres, dtype=np.float64).reshape(-1, 2),
        np.asarray(_headings(headings, np.asarray(centres).reshape(-1, 2))),
    )


def cross(point: np.ndarray, size: float = 0.8) -> np.ndarray:
    """The two strokes (2, 2, 2) of an X of width ``size`` centred at ``point``."""
    h = size / 2.0
    x, y = float(point[0]), float(point[1])
    return np.array(
        [[[x - h, y - h], [x + h, y + h]], [[x - h, y + h], [x + h, y - h]]], dtype=np.float32
    )


def rectangle(x0: float, y0: float, x1: float, y1: float) -> np.ndarray:
    """A closed strip (5, 2) around the axis-aligned box [x0, x1] x [y0, y1]."""
    return np.array([[x0, y0], [x1, y0], [x1, y1], [x0, y1], [x0, y0]], dtype=np.float32)


def closed(polygon: np.ndarray) -> np.ndarray:
    """A polygon's vertices (k, 2) as a closed strip (its first point repeated at the end)."""
    poly = np.asarray(polygon, dtype=np.float32).reshape(-1, 2)
    if len(poly) and not np.array_equal(poly[0], poly[-1]):
        poly = np.vstack([poly, poly[:1]])
    return poly
