"""Which robots are alone: nothing they could touch within the next physics step.

A robot whose square cannot reach another robot, a wall or an obstacle before the next check
needs no collision shape in the space: pymunk moves its body exactly as it moves a body with
a shape that touches nothing (the drive acts on the body), and the space step skips its
bounding-box upkeep and pair search, most of a step's cost in a sparse swarm. ``Lone`` tells
the world which robots may lose their shape and which must get it back, with a band between
the two distances so that a robot does not go in and out every step.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

#: Up to this many robots one N x N distance matrix finds the nearest neighbours; above, the
#: compiled cell-list kernel (as the sensors do).
PAIRWISE_MAX = 200
#: Slack on every reach [sizes], for the contact solver's position correction.
SLACK = 0.1
#: The band between needing a shape and giving it up [sizes].
BAND = 0.5


class Lone:
    """Distances that decide the shapes, for robots whose square has circumradius ``radius``
    (skin included) in a ``width`` x ``height`` arena with these obstacle polygons."""

    def __init__(
        self, radius: float, width: float, height: float, obstacles: Sequence[np.ndarray]
    ) -> None:
        self.radius = float(radius)
        self.width = float(width)
        self.height = float(height)
        boxes = [(p[:, 0].min(), p[:, 1].min(), p[:, 0].max(), p[:, 1].max()) for p in obstacles]
        self._boxes = np.array(boxes, dtype=float).reshape(-1, 4)

    def split(self, xy: np.ndarray, reach: float) -> tuple[np.ndarray, np.ndarray]:
        """(near, far) bool per robot: ``near`` robots could touch something within ``reach``
        (the most any body moves before the next check, so two robots close by at most
        twice that) and must have their shape; ``far`` robots are farther than that by the
        band and may give it up. Robots in between keep what they have."""
        to_robot_in, to_robot_out, to_static_in, to_static_out = self.reaches(reach)
        nearest = _nearest(xy, to_robot_out)
        static = self._static_distance(xy)
        near = (nearest < to_robot_in) | (static < to_static_in)
        far = (nearest >= to_robot_out) & (static >= to_static_out)
        return near, far

    def reaches(self, reach: float) -> tuple[float, float, float, float]:
        """The distances ``split`` compares with: to the nearest robot (in, out) and to the
        nearest wall or obstacle (in, out), for a step in which no body moves more than
        ``reach``."""
        to_robot_in = 2.0 * (self.radius + reach) + SLACK
        to_static_in = self.radius + reach + SLACK
        return to_robot_in, to_robot_in + BAND, to_static_in, to_static_in + BAND

    @property
    def boxes(self) -> np.ndarray:
        """(k, 4) the obstacles' bounding boxes, x0, y0, x1, y1 a row (do not modify)."""
        return self._boxes

    def _static_distance(self, xy: np.ndarray) -> np.ndarray:
        """A lower bound of each robot centre's distance to the walls and obstacles (an
        obstacle counts by its bounding box: conservative, and obstacles are few)."""
        x, y = xy[:, 0], xy[:, 1]
        d = np.minimum(np.minimum(x, self.width - x), np.minimum(y, self.height - y))
        for x0, y0, x1, y1 in self._boxes:
            dx = np.maximum(np.maximum(x0 - x, x - x1), 0.0)
            dy = np.maximum(np.maximum(y0 - y, y - y1), 0.0)
            np.minimum(d, np.sqrt(dx * dx + dy * dy), out=d)
        return d


def coast(st: np.ndarray, force: np.ndarray, h: float, moment: float, substeps: int) -> np.ndarray:
    """The (angle, x, y, vx, vy, w) rows ``st`` after a step of ``substeps`` substeps of ``h``
    outside the space, under ``force`` (fx, fy, torque) rows on bodies of mass 1 and this
    ``moment``: chipmunk's own integration of a body that touches nothing
    (``cpBodyUpdatePosition`` then ``cpBodyUpdateVelocity`` per substep, the force in each,
    no damping or gravity), float operation for float operation, so a robot moves to the bit
    as it would in the space."""
    a, x, y, vx, vy, w = (st[:, c].copy() for c in range(6))
    fx, fy, t = (force[:, c] for c in range(3))
    i_inv = 1.0 / moment
    for _ in range(substeps):
        x = x + (vx + 0.0) * h
        y = y + (vy + 0.0) * h
        a = a + (w + 0.0) * h
        vx = vx * 1.0 + (0.0 + fx * 1.0) * h
        vy = vy * 1.0 + (0.0 + fy * 1.0) * h
        w = w * 1.0 + t * i_inv * h
    return np.stack([a, x, y, vx, vy, w], axis=1)


def _nearest(xy: np.ndarray, radius: float) -> np.ndarray:
    """Each point's distance to its nearest other point if that is within ``radius``, else
    infinity."""
    n = len(xy)
    if n < 2:
        return np.full(n, np.inf)
    if n <= PAIRWISE_MAX:
        d = np.hypot(xy[:, None, 0] - xy[None, :, 0], xy[:, None, 1] - xy[None, :, 1])
        np.fill_diagonal(d, np.inf)
        best = d.min(axis=1)
        return np.where(best <= radius, best, np.inf)
    kernel = _compiled.get("nearest")
    if kernel is None:
        kernel = _compiled["nearest"] = _compile()
    return kernel(np.ascontiguousarray(xy, dtype=np.float64), float(radius))


_compiled: dict[str, Any] = {}


def _compile() -> Any:
    """The cell-list kernel for ``_nearest`` (numba, cached on disk; imported only by swarms
    above ``PAIRWISE_MAX``). Points are bucketed by a counting sort into square cells of at
    least ``radius``, so each point measures only the points in the 3 x 3 cells around it."""
    import numba

    @numba.njit(cache=True, nogil=True)
    def nearest(xy: np.ndarray, radius: float) -> np.ndarray:
        n = xy.shape[0]
        out = np.full(n, np.inf)
        x0, y0 = xy[:, 0].min(), xy[:, 1].min()
        extent = max(xy[:, 0].max() - x0, xy[:, 1].max() - y0)
        cell = max(radius, extent / (2.0 * np.sqrt(n)))  # at most about 4 n cells
        nx = int(extent / cell) + 1
        gx = np.empty(n, dtype=np.intp)
        gy = np.empty(n, dtype=np.intp)
        start = np.zeros(nx * nx + 1, dtype=np.intp)
        for i in range(n):
            gx[i] = int((xy[i, 0] - x0) / cell)
            gy[i] = int((xy[i, 1] - y0) / cell)
            start[gx[i] * nx + gy[i] + 1] += 1
        for c in range(nx * nx):
            start[c + 1] += start[c]
        fill = start[:-1].copy()
        order = np.empty(n, dtype=np.intp)
        for i in range(n):
            c = gx[i] * nx + gy[i]
            order[fill[c]] = i
            fill[c] += 1
        r2 = radius * radius
        for a in range(n):
            xa, ya = xy[a, 0], xy[a, 1]
            best = np.inf
            for cx in range(max(gx[a] - 1, 0), min(gx[a] + 2, nx)):
                for cy in range(max(gy[a] - 1, 0), min(gy[a] + 2, nx)):
                    c = cx * nx + cy
                    for k in range(start[c], start[c + 1]):
                        b = order[k]
                        if b != a:
                            dx = xy[b, 0] - xa
                            dy = xy[b, 1] - ya
                            d2 = dx * dx + dy * dy
                            if d2 < best:
                                best = d2
            if best <= r2:
                out[a] = np.sqrt(best)
        return out

    return nearest
