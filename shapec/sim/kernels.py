"""Compiled kernels (numba) for the sensing that touches every robot of a large swarm.

Each kernel computes exactly what the numpy code it replaces computed, float operation for
float operation (no fast-math: no reassociation, no fused multiply-adds), so a run is the same
bit for bit; only the way the candidates are found differs. numba is imported and the kernels
compiled (cached on disk) at their first use, which only swarms above ``sensing.PAIRWISE_MAX``
robots reach: small runs never pay for it.
"""

from __future__ import annotations

from typing import Any

import numpy as np

_compiled: dict[str, Any] = {}


def nearest_within(xy: np.ndarray, radius: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(a, b, d): every point a (ascending) with another point within ``radius``, its nearest
    such point b (ties to the smaller index) and their distance ``sqrt(dx * dx + dy * dy)``.
    The points are bucketed in square cells a little larger than ``radius``, so each point
    measures only the points in the 3 x 3 cells around it: linear in the points."""
    kernel = _compiled.get("nearest")
    if kernel is None:
        kernel = _compiled["nearest"] = _compile_nearest()
    xy = np.ascontiguousarray(xy, dtype=np.float64)
    best, dist = kernel(xy, float(radius), float(radius) * (1.0 + 1e-9) + 1e-9)
    a = np.flatnonzero(best >= 0)
    return a, best[a], dist[a]


def _compile_nearest() -> Any:
    import numba

    @numba.njit(cache=True, nogil=True)
    def nearest(xy: np.ndarray, radius: float, cell: float) -> tuple[np.ndarray, np.ndarray]:
        n = xy.shape[0]
        best = np.full(n, -1, dtype=np.intp)
        dist = np.full(n, np.inf)
        if n == 0:
            return best, dist
        x0 = xy[:, 0].min()
        y0 = xy[:, 1].min()
        # At most about 4 n cells, however sparse the points (larger cells stay correct).
        extent = max(xy[:, 0].max() - x0, xy[:, 1].max() - y0)
        cell = max(cell, extent / (2.0 * np.sqrt(n)))
        gx = np.empty(n, dtype=np.intp)
        gy = np.empty(n, dtype=np.intp)
        for i in range(n):
            gx[i] = int((xy[i, 0] - x0) / cell)
            gy[i] = int((xy[i, 1] - y0) / cell)
        nx = gx.max() + 1
        ny = gy.max() + 1
        key = gx * ny + gy
        order = np.argsort(key, kind="mergesort")
        start = np.zeros(nx * ny + 1, dtype=np.intp)
        for i in range(n):
            start[key[i] + 1] += 1
        for c in range(nx * ny):
            start[c + 1] += start[c]
        for a in range(n):
            xa, ya = xy[a, 0], xy[a, 1]
            bd = np.inf
            bb = -1
            for cx in range(max(gx[a] - 1, 0), min(gx[a] + 2, nx)):
                for cy in range(max(gy[a] - 1, 0), min(gy[a] + 2, ny)):
                    c = cx * ny + cy
                    for k in range(start[c], start[c + 1]):
                        b = order[k]
                        if b == a:
                            continue
                        dx = xy[b, 0] - xa
                        dy = xy[b, 1] - ya
                        d = np.sqrt(dx * dx + dy * dy)
                        if d <= radius and (d < bd or (d == bd and b < bb)):
                            bd = d
                            bb = b
            best[a] = bb
            dist[a] = bd
        return best, dist

    return nearest
