"""The swarm channel's compiled kernel (numba): who hears each broadcast of a tick.

``heard`` buckets the robot centres in square cells (a counting sort, linear in the robots)
and, for each broadcast, measures only the robots in the cells its disc touches (up to
``SCAN_MAX`` broadcasts, no cells: each looks at every robot's offset, cheaper than the
sort), with the exact tests of ``SwarmChannel.receivers`` on the same floats in the same
order (``hypot``; the beacon's ``dx cos + dy sin`` as a product, a product and a sum: no
fast-math, so no fused multiply-adds): the same receivers, ascending, as the per-message
numpy expressions. numba is imported and the kernel compiled (cached on disk, next to this
module) at its first use.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

_compiled: dict[str, Any] = {}

#: The least side of a cell [sizes]; sparse swarms get larger cells (at most about 4 cells a
#: robot), so bucketing stays linear in the robots however large the arena.
CELL = 2.5

#: The columns of ``heard``'s table of broadcasts, a row each.
COLUMNS = ("x", "y", "range", "cos_normal", "sin_normal", "beacon", "relayed", "sender")

#: Up to this many broadcasts a tick each tests every robot's box instead (no cells).
SCAN_MAX = 6


def load() -> None:
    """Compile (or load from the disk cache) the kernel now: a run of a large swarm pays
    numba's start-up in its setup, not in its first tick."""
    docked, table = np.zeros(2, dtype=bool), np.zeros((2, len(COLUMNS)))
    # numba loads a kernel's code at its first call for the argument types: the centres as
    # a run passes them (a view of the (N, 3) poses) and as a contiguous (N, 2) array.
    for xy in (np.zeros((2, 3))[:, :2], np.zeros((2, 2))):
        _kernel()(xy, docked, table, 0.0, SCAN_MAX)


def heard(
    xy: np.ndarray,
    docked: np.ndarray,
    msgs: np.ndarray,
    cos_half: float,
    scan_max: int | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """(receivers, counts): the ids of the robots that hear each broadcast, the first
    ``counts[0]`` for the first broadcast and so on, each broadcast's ascending.

    ``xy``: (N, 2) float64 robot centres (a view will do); ``docked``: bool per robot;
    ``msgs``: (k, 8) float64, a row per broadcast (``COLUMNS``): where it is heard from (the
    beacon's face centre, else the sender's position), its range, the beacon's normal (cos,
    sin), 1.0 for a (not relayed) beacon, 1.0 for a relayed one, and the sender (who never
    hears itself). A beacon reaches the free robots in its half disc
    (``cos_half``: the cosine of its half angle), a relayed one the free robots in range, any
    other broadcast every robot in range."""
    scan = SCAN_MAX if scan_max is None else scan_max
    return _kernel()(xy, docked, msgs, float(cos_half), scan)  # type: ignore[no-any-return]


def _kernel() -> Any:
    kernel = _compiled.get("heard")
    if kernel is None:
        kernel = _compiled["heard"] = _compile()
    return kernel


def _compile() -> Any:
    import numba

    @numba.njit(cache=True, nogil=True)
    def heard(
        xy: np.ndarray, docked: np.ndarray, msgs: np.ndarray, cos_half: float, scan_max: int
    ) -> tuple[np.ndarray, np.ndarray]:
        n, k = xy.shape[0], msgs.shape[0]
        counts = np.zeros(k, dtype=np.intp)
        got = np.empty(max(n, 16), dtype=np.intp)
        if n == 0 or k == 0:
            return got[:0], counts
        x, y = xy[:, 0], xy[:, 1]
        x0, y0 = x.min(), y.min()
        if k <= scan_max:
            # A few broadcasts: each tests every robot (its box first), cheaper than cells.
            cell, nx, ny = np.inf, 1, 1
            start = np.array([0, n])
            order = np.arange(n)
        else:
            # A counting sort of the robots by cell (stable: a cell's robots stay ascending).
            extent = max(x.max() - x0, y.max() - y0)
            cell = max(CELL, extent / (2.0 * math.sqrt(n)))
            gx = np.empty(n, dtype=np.intp)
            gy = np.empty(n, dtype=np.intp)
            for i in range(n):
                gx[i] = int((x[i] - x0) / cell)
                gy[i] = int((y[i] - y0) / cell)
            nx, ny = gx.max() + 1, gy.max() + 1
            start = np.zeros(nx * ny + 1, dtype=np.intp)
            for i in range(n):
                start[gx[i] * ny + gy[i] + 1] += 1
            for c in range(nx * ny):
                start[c + 1] += start[c]
            fill = start[:-1].copy()
            order = np.empty(n, dtype=np.intp)
            for i in range(n):
                c = gx[i] * ny + gy[i]
                order[fill[c]] = i
                fill[c] += 1
        m = 0
        for q in range(k):
            px, py, r, cos_n, sin_n = msgs[q, 0], msgs[q, 1], msgs[q, 2], msgs[q, 3], msgs[q, 4]
            beacon, relayed, s = msgs[q, 5] != 0.0, msgs[q, 6] != 0.0, int(msgs[q, 7])
            # The cells (and the box) of a disc a little larger than the range; the exact
            # tests decide (a robot within the range is well inside the box).
            reach = r * (1.0 + 1e-9) + 1e-9
            lo_x = max(int(np.floor((px - reach - x0) / cell)), 0)
            hi_x = min(int(np.floor((px + reach - x0) / cell)), nx - 1)
            lo_y = max(int(np.floor((py - reach - y0) / cell)), 0)
            hi_y = min(int(np.floor((py + reach - y0) / cell)), ny - 1)
            first = m
            if hi_y >= lo_y:
                for c in range(lo_x, hi_x + 1):
                    for p in range(start[c * ny + lo_y], start[c * ny + hi_y + 1]):
                        j = order[p]
                        dx = x[j] - px
                        dy = y[j] - py
                        if abs(dx) > reach or abs(dy) > reach or j == s:
                            continue
                        dist = np.hypot(dx, dy)
                        if not dist <= r:
                            continue
                        if beacon:
                            # the IR beacon shines outward; members sit behind it
                            if docked[j]:
                                continue
                            along = dx * cos_n + dy * sin_n
                            if not along >= dist * cos_half - 1e-12:
                                continue
                        elif relayed and docked[j]:
                            continue
                        if m == got.shape[0]:
                            grown = np.empty(2 * m, dtype=np.intp)
                            grown[:m] = got
                            got = grown
                        got[m] = j
                        m += 1
            if nx * ny > 1:
                got[first:m] = np.sort(got[first:m])
            counts[q] = m - first
        return got[:m], counts

    return heard
