"""The world's static shapes: the walls around the arena and the obstacle polygons, as
convex pieces on the space's static body (pymunk collides convex polygons only)."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pymunk
import pymunk.autogeometry

WALL_TYPE = 2
OBSTACLE_TYPE = 3
#: Walls are boxes this thick just outside the arena.
WALL_THICKNESS = 2.0


def _is_convex(points: np.ndarray) -> bool:
    """Whether a simple polygon's vertices turn one way only."""
    d = np.roll(points, -1, axis=0) - points
    cross = d[:, 0] * np.roll(d[:, 1], -1) - d[:, 1] * np.roll(d[:, 0], -1)
    return bool(np.all(cross >= -1e-12) or np.all(cross <= 1e-12))


def _convex_parts(points: np.ndarray) -> list[list[tuple[float, float]]]:
    """A polygon as convex pieces pymunk can collide (Poly takes the convex hull otherwise)."""
    pts = [(float(x), float(y)) for x, y in points]
    if _is_convex(points):
        return [pts]
    closed = [*pts, pts[0]]
    if pymunk.area_for_poly(closed) < 0:
        closed = closed[::-1]  # convex_decomposition wants the other winding
    return [
        list(map(tuple, part)) for part in pymunk.autogeometry.convex_decomposition(closed, 0.0)
    ]


def add_walls(space: pymunk.Space, width: float, height: float, friction: float) -> None:
    """Four thick boxes just outside [0, width] x [0, height]."""
    w, h, t = width, height, WALL_THICKNESS
    body = space.static_body
    boxes = (
        ((-t, -t), (0.0, h + t)),
        ((w, -t), (w + t, h + t)),
        ((-t, -t), (w + t, 0.0)),
        ((-t, h), (w + t, h + t)),
    )
    for (x0, y0), (x1, y1) in boxes:
        shape = pymunk.Poly(body, [(x0, y0), (x1, y0), (x1, y1), (x0, y1)])
        shape.friction = friction
        shape.collision_type = WALL_TYPE
        space.add(shape)


def add_obstacles(space: pymunk.Space, obstacles: Sequence[np.ndarray], friction: float) -> None:
    """Each (k >= 3, 2) polygon as convex pieces."""
    body = space.static_body
    for poly in obstacles:
        if poly.ndim != 2 or poly.shape[1] != 2 or len(poly) < 3:
            raise ValueError(f"an obstacle must be a (k >= 3, 2) polygon, got {poly.shape}")
        for part in _convex_parts(poly):
            shape = pymunk.Poly(body, part)
            shape.friction = friction
            shape.collision_type = OBSTACLE_TYPE
            space.add(shape)
