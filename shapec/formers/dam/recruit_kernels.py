"""Compiled (numba) checks of a recruit's path ahead, bit for bit ``RecruitSensing``'s numpy.

``path_ahead`` is the part of the path a recruit checks for robots (the next dozen of the
points 0.25 apart from the one nearest the recruit, without those within 0.6 of it) and
``near_path`` which sensed robots come within the clearance of it. Each computes what the
numpy expressions compute: the same ``hypot`` (the C library's, which is numpy's and numba's
``math.hypot``), the first of equal minima as ``argmin`` takes it, and a minimum below the
clearance exactly when some distance is (no fast-math). What they save is the dozen numpy
calls on arrays of a dozen rows a following recruit made every tick. Importing this module
imports numba and loads the kernels from numba's on-disk cache (compiling them once per
install); recruits use them only where the run's planners are compiled (big swarms).
"""

from __future__ import annotations

import math

import numba
import numpy as np

_jit = numba.njit(cache=True, nogil=True)

#: Points of the path checked ahead of the nearest one, and the nearest ones skipped [sizes].
AHEAD_POINTS = 12
SKIP_NEAR = 0.6


@_jit
def path_ahead(pts: np.ndarray, x: float, y: float) -> np.ndarray:
    """The rows of ``pts`` from the one nearest (x, y) on (at most ``AHEAD_POINTS``) that lie
    farther than ``SKIP_NEAR`` from it: ``pts[k : k + 12][d0[k : k + 12] > 0.6]``."""
    m = pts.shape[0]
    best = math.inf
    k = 0
    for i in range(m):
        d = math.hypot(pts[i, 0] - x, pts[i, 1] - y)
        if d < best:  # the first of equal minima, as argmin
            best, k = d, i
    end = min(k + AHEAD_POINTS, m)
    out = np.empty((end - k, 2))
    n = 0
    for i in range(k, end):
        if math.hypot(pts[i, 0] - x, pts[i, 1] - y) > SKIP_NEAR:
            out[n, 0], out[n, 1] = pts[i, 0], pts[i, 1]
            n += 1
    return out[:n]


@_jit
def near_path(ahead: np.ndarray, sensed: np.ndarray, clearance: float) -> np.ndarray:
    """The indices (ascending) of the sensed robots within ``clearance`` of a point of
    ``ahead``: ``flatnonzero(min over the points of their distances < clearance)``."""
    out = np.empty(sensed.shape[0], dtype=np.int64)
    n = 0
    for j in range(sensed.shape[0]):
        for i in range(ahead.shape[0]):
            if math.hypot(ahead[i, 0] - sensed[j, 0], ahead[i, 1] - sensed[j, 1]) < clearance:
                out[n] = j
                n += 1
                break
    return out[:n]


def warm() -> None:
    """Load both kernels now (numba's start-up in a run's setup, not in its first tick),
    for the argument types a run passes."""
    pts = np.zeros((2, 2))
    near_path(path_ahead(pts, 0.0, 0.0), pts, 1.0)


__all__ = ["AHEAD_POINTS", "SKIP_NEAR", "near_path", "path_ahead", "warm"]
