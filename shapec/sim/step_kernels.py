"""Compiled kernels (numba) for the world's step in a big swarm: the force drive, the lone
robots' integration, the state read and the lone check, each one loop over the robots.

Each kernel computes what the numpy code of ``shapec.sim.world`` and ``shapec.sim.lone``
computes, float operation for float operation and in the same order (no fast-math: no
reassociation, no fused multiply-adds; ``math.cos`` and ``math.sin`` are the C library's, as
numpy's are on this install), so a run is the same bit for bit with the kernels or without;
what they save is the dozens of numpy calls, temporaries and fancy-index copies a step made
over all N robots. All release the GIL (``nogil``): the lone robots' integration runs in a
worker thread while the main thread is inside chipmunk's native step (``shapec.sim.overlap``).
Importing this module imports numba and loads the kernels from numba's on-disk cache (compiling
them once per install); the world imports it only for swarms above ``world.KERNEL_MIN`` robots,
so small runs never pay for it.
"""

from __future__ import annotations

import math

import numba
import numpy as np

_jit = numba.njit(cache=True, nogil=True)


@_jit
def clamp(x: float, lo: float, hi: float) -> float:
    # np.minimum(np.maximum(x, lo), hi): a NaN stays a NaN.
    if x < lo:
        x = lo
    if x > hi:
        x = hi
    return x


@_jit
def drive(
    state: np.ndarray,
    v: np.ndarray,
    w: np.ndarray,
    aimed: np.ndarray,
    hold: np.ndarray,
    bumped: np.ndarray,
    update_hold: bool,
    gain: float,
    hold_max: float,
    dv_max: float,
    dw_max: float,
    scale: np.ndarray,
    force: np.ndarray,
    out: np.ndarray,
    robots: np.ndarray,
    rows: np.ndarray,
) -> bool:
    """``World._drive``: the hold (if ``update_hold``), then each robot's force and
    torque into ``force`` and, for ``robots``, into the batch ``rows`` of ``out``;
    returns whether some robot holds a turn."""
    n = state.shape[0]
    holding = False
    if update_hold:
        keep = 1.0 - gain
        for i in range(n):
            h = hold[i] * keep
            h = h - gain * (state[i, 5] - aimed[i])
            if not bumped[i]:
                h = 0.0
            h = clamp(h, -hold_max, hold_max)
            hold[i] = h
            if h != 0.0:
                holding = True
    lim2 = dv_max * dv_max
    for i in range(n):
        phi = state[i, 0]
        dx = math.cos(phi) * v[i]
        dy = math.sin(phi) * v[i]
        dw = w[i] - state[i, 5]
        dx = dx - state[i, 3]
        dy = dy - state[i, 4]
        if holding:
            dw = dw + hold[i]
        sq = dx * dx + dy * dy
        if sq > lim2:
            k = dv_max / math.sqrt(sq)
            dx = dx * k
            dy = dy * k
        dw = clamp(dw, -dw_max, dw_max)
        aimed[i] = state[i, 5] + dw
        force[i, 0] = dx * scale[i, 0]
        force[i, 1] = dy * scale[i, 1]
        force[i, 2] = dw * scale[i, 2]
    for k in range(robots.shape[0]):
        i, r = robots[k], rows[k]
        out[r, 0] = force[i, 0]
        out[r, 1] = force[i, 1]
        out[r, 2] = force[i, 2]
    return holding


@_jit
def travel(old: np.ndarray, new: np.ndarray, i: int, free: np.ndarray, dist: np.ndarray) -> None:
    # World._read_bodies: the step's path length, times 0.0 on a docked row (times 1.0,
    # an exact no-op, on a free one).
    dx = new[i, 1] - old[i, 1]
    dy = new[i, 2] - old[i, 2]
    dist[i] += math.sqrt(dx * dx + dy * dy) * free[i]


@_jit
def coast(
    old: np.ndarray,
    new: np.ndarray,
    force: np.ndarray,
    robots: np.ndarray,
    h: float,
    i_inv: float,
    substeps: int,
    free: np.ndarray,
    dist: np.ndarray,
) -> None:
    """``World._coast`` of the ``robots`` outside the space into their rows of ``new``,
    and their path length: chipmunk's integration of a body that touches nothing."""
    for k in range(robots.shape[0]):
        i = robots[k]
        a, x, y = old[i, 0], old[i, 1], old[i, 2]
        vx, vy, w = old[i, 3], old[i, 4], old[i, 5]
        fx, fy, t = force[i, 0], force[i, 1], force[i, 2]
        for _ in range(substeps):
            x = x + (vx + 0.0) * h
            y = y + (vy + 0.0) * h
            a = a + (w + 0.0) * h
            vx = vx * 1.0 + (0.0 + fx * 1.0) * h
            vy = vy * 1.0 + (0.0 + fy * 1.0) * h
            w = w * 1.0 + t * i_inv * h
        new[i, 0], new[i, 1], new[i, 2] = a, x, y
        new[i, 3], new[i, 4], new[i, 5] = vx, vy, w
        travel(old, new, i, free, dist)


@_jit
def gather(
    rows: np.ndarray,
    in_rows: np.ndarray,
    robots: np.ndarray,
    old: np.ndarray,
    new: np.ndarray,
    free: np.ndarray,
    dist: np.ndarray,
) -> None:
    """The batch ``rows`` of the robots in the space into their rows of ``new``, and
    their path length."""
    for k in range(robots.shape[0]):
        i, r = robots[k], in_rows[k]
        for c in range(6):
            new[i, c] = rows[r, c]
        travel(old, new, i, free, dist)


@_jit
def hold_still(state: np.ndarray, robots: np.ndarray, new: np.ndarray) -> None:
    """Rows of ``robots`` copied unchanged (a read without a step)."""
    for k in range(robots.shape[0]):
        i = robots[k]
        for c in range(6):
            new[i, c] = state[i, c]


@_jit
def fastest2(state: np.ndarray) -> float:
    """The largest vx * vx + vy * vy of all rows (0.0 without rows)."""
    best = 0.0
    for i in range(state.shape[0]):
        s = state[i, 3] * state[i, 3] + state[i, 4] * state[i, 4]
        if s > best or s != s:
            best = s
    return best


@_jit
def nearest2(state: np.ndarray, radius: float) -> np.ndarray:
    """Each robot's squared distance to its nearest other robot, where that is at most
    ``radius``; infinity else (``lone._nearest`` before its square root: the minimum is
    exact, so the order of the search does not matter). A counting sort into square cells
    of at least ``radius``, the centres copied in cell order; each robot, visited in cell
    order, measures the 3 x 3 cells around its own (memory read in runs, not at random)."""
    n = state.shape[0]
    out = np.full(n, np.inf)
    if n < 2:
        return out
    x0, y0, x1, y1 = state[0, 1], state[0, 2], state[0, 1], state[0, 2]
    for i in range(n):
        x0, x1 = min(x0, state[i, 1]), max(x1, state[i, 1])
        y0, y1 = min(y0, state[i, 2]), max(y1, state[i, 2])
    extent = max(x1 - x0, y1 - y0)
    cell = max(radius, extent / (2.0 * np.sqrt(n)))  # at most about 4 n cells
    nx = int(extent / cell) + 1
    key = np.empty(n, dtype=np.intp)
    start = np.zeros(nx * nx + 1, dtype=np.intp)
    for i in range(n):
        key[i] = int((state[i, 1] - x0) / cell) * nx + int((state[i, 2] - y0) / cell)
        start[key[i] + 1] += 1
    for c in range(nx * nx):
        start[c + 1] += start[c]
    fill = start[:-1].copy()
    order = np.empty(n, dtype=np.intp)
    xs = np.empty(n)
    ys = np.empty(n)
    for i in range(n):
        k = fill[key[i]]
        order[k] = i
        xs[k], ys[k] = state[i, 1], state[i, 2]
        fill[key[i]] += 1
    r2 = radius * radius
    for ka in range(n):
        a = order[ka]
        gx, gy = key[a] // nx, key[a] % nx
        xa, ya = xs[ka], ys[ka]
        best = np.inf
        for cx in range(max(gx - 1, 0), min(gx + 2, nx)):
            lo = cx * nx + max(gy - 1, 0)
            hi = cx * nx + min(gy + 2, nx)  # the column's 3 cells: one run of rows
            for kb in range(start[lo], start[hi]):
                if kb != ka:
                    dx = xs[kb] - xa
                    dy = ys[kb] - ya
                    d2 = dx * dx + dy * dy
                    if d2 < best:
                        best = d2
        if best <= r2:
            out[a] = best
    return out


@_jit
def lone_split(
    state: np.ndarray,
    inside: np.ndarray,
    docked: np.ndarray,
    bumped: np.ndarray,
    robot_in: float,
    robot_out: float,
    static_in: float,
    static_out: float,
    width: float,
    height: float,
    boxes: np.ndarray,
    back: np.ndarray,
    far: np.ndarray,
) -> int:
    """``Lone.split`` and ``World._update_lone``'s masks: ``back`` the robots outside
    that must come in, ``far`` those inside that may leave; returns how many move."""
    near2 = nearest2(state, robot_out)
    moves = 0
    for i in range(state.shape[0]):
        nearest = math.sqrt(near2[i])  # sqrt(inf) is inf, as lone._nearest's
        x, y = state[i, 1], state[i, 2]
        d = min(min(x, width - x), min(y, height - y))
        for b in range(boxes.shape[0]):
            dx = max(max(boxes[b, 0] - x, x - boxes[b, 2]), 0.0)
            dy = max(max(boxes[b, 1] - y, y - boxes[b, 3]), 0.0)
            d = min(d, math.sqrt(dx * dx + dy * dy))
        near = nearest < robot_in or d < static_in
        back[i] = near and not inside[i]
        far[i] = (nearest >= robot_out and d >= static_out and inside[i]
                  and not docked[i] and not bumped[i])  # fmt: skip
        moves += back[i] + far[i]
    return moves


@_jit
def map_rows(
    ids: np.ndarray, inside: np.ndarray, docked: np.ndarray, body_ids: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """``World._map_rows``: (robots in the space ascending, the batch row of each, robots
    outside ascending, the free robots in the space, their rows) from the batch's native
    ``ids`` (unique) and the robots' ``body_ids``."""
    order = np.argsort(ids)
    sorted_ids = ids[order]
    n = inside.shape[0]
    n_in = 0
    n_drive = 0
    for i in range(n):
        if inside[i]:
            n_in += 1
            if not docked[i]:
                n_drive += 1
    in_robots = np.empty(n_in, dtype=np.intp)
    in_rows = np.empty(n_in, dtype=np.intp)
    out_robots = np.empty(n - n_in, dtype=np.intp)
    drive_in = np.empty(n_drive, dtype=np.intp)
    drive_rows = np.empty(n_drive, dtype=np.intp)
    k = o = d = 0
    for i in range(n):
        if inside[i]:
            row = order[np.searchsorted(sorted_ids, body_ids[i])]
            in_robots[k], in_rows[k] = i, row
            k += 1
            if not docked[i]:
                drive_in[d], drive_rows[d] = i, row
                d += 1
        else:
            out_robots[o] = i
            o += 1
    return in_robots, in_rows, out_robots, drive_in, drive_rows


#: The kernels by name, as ``World`` calls them.
KERNELS = {
    "drive": drive,
    "coast": coast,
    "gather": gather,
    "hold_still": hold_still,
    "fastest2": fastest2,
    "lone_split": lone_split,
    "map_rows": map_rows,
}


def warm() -> None:
    """Call every kernel once on three robots, with the argument types the world passes:
    numba loads a kernel's machine code from its cache at the first call (about 1 s for
    the first here, most of it numba's own start), which then falls in the swarm's setup
    rather than in its first step."""
    n = 3
    state = np.zeros((n, 6))
    state[:, 1] = state[:, 2] = np.arange(n, dtype=float)
    f, b, idx = np.zeros(n), np.zeros(n, dtype=bool), np.arange(n, dtype=np.intp)
    rows = np.zeros((n, 3))
    drive(state, f, f, f.copy(), f.copy(), b, True, 0.5, 1.0, 3.0, 6.0, rows, rows.copy(),
          rows.copy(), idx, idx)  # fmt: skip
    new = state.copy()
    coast(state, new, rows, idx, 0.025, 1.0, 2, f, f.copy())
    gather(state, idx, idx, state, new, f, f.copy())
    hold_still(state, idx, new)
    lone_split(state, b, b, b, 1.0, 2.0, 1.0, 2.0, 10.0, 10.0, np.zeros((0, 4)), b.copy(),
               b.copy())  # fmt: skip
    fastest2(state)
    ids = np.arange(n, dtype=np.uintp)
    map_rows(ids, b, b, ids)
