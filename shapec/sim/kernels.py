"""Compiled kernels (numba) for the sensing that touches every robot: the sensor frame.

Each kernel computes exactly what the numpy code it replaces computed, float operation for
float operation (no fast-math: no reassociation, no fused multiply-adds), so a run is the same
bit for bit; only the way the candidates are found differs. ``frame_chunk`` (large swarms:
cell lists and a table of each cell's candidate modules, a chunk of robots at a time) and
``frame_readings_small`` (every pair, the N x N matrix's rule) pick each robot's nearest free
robot and nearest module and its wall; the bearings' arctan2 stays numpy's,
``frame_bearings`` and ``chunk_bearings`` wrap them. numba is imported and the kernels loaded
(cached on disk) by ``load_frame_kernels``, once a process, when a run is set up.
"""

from __future__ import annotations

from typing import Any

import numpy as np

_compiled: dict[str, Any] = {}
# The frame kernels' helpers, set by ``_compile_frame_kernels``.
_nb_bucket = _nb_consider = _nb_near_module = _nb_wrap = _nb_offsets = _nb_readings = None
_nb_cell = _nb_span = _nb_candidates = _nb_bearings_row = None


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


def frame_prep(
    poses: np.ndarray, free: np.ndarray, bounds: np.ndarray, radius: float
) -> tuple[Any, ...]:
    """The free robots' cell list of a large frame (``free``: their ids, ascending) and, for
    each chunk (``bounds``: chunk k is the robots bounds[k]..bounds[k+1]-1), the order its
    free robots are visited in: the arguments of ``frame_chunk`` every chunk shares."""
    kernel = _compiled.get("prep")
    if kernel is None:
        _compile_frame_kernels()
        kernel = _compiled["prep"]
    r = float(radius)
    return kernel(poses, free, bounds, r * (1.0 + 1e-9) + 1e-9)


def frame_chunk(
    k: int,
    bounds: np.ndarray,
    poses: np.ndarray,
    radius: float,
    prep: tuple[Any, ...],
    free: np.ndarray,
    docked: np.ndarray,
    arena: tuple[float, float],
    normals: np.ndarray,
    modules: tuple[Any, ...],
    out: tuple[np.ndarray, ...],
) -> int:
    """The picks of chunk k of a large frame (the robots lo..hi-1, lo = bounds[k], hi =
    bounds[k + 1]) into their rows of ``out`` (near_d, near_j, module_d, module_k, wall_d,
    towards, bumped, y, x): each free robot's nearest free robot within ``radius``
    (``prep``: ``frame_prep``'s cell list), each robot's nearest module (``modules``: a
    ``sensing.ModuleGrid``'s arrays) and nearest arena wall, and from y[3 lo], x[3 lo] on
    the offsets (dy, dx) whose ``arctan2`` the bearings need: to its free pick (if any), to
    its module (if any) and its bump normal (if not (+0, +0), whose angle is +0). Returns
    how many offsets. Writes only those rows (numba ``nogil``): chunks may run in two
    threads at once."""
    kernel = _compiled.get("chunk")
    if kernel is None:
        _compile_frame_kernels()
        kernel = _compiled["chunk"]
    return kernel(k, bounds[k], bounds[k + 1], poses, float(radius), *prep, free, docked,
                  float(arena[0]), float(arena[1]), normals, *modules, *out)  # fmt: skip


def chunk_bearings(
    lo: int,
    hi: int,
    ang: np.ndarray,
    poses: np.ndarray,
    out: tuple[np.ndarray, ...],
    bearings: tuple[np.ndarray, ...],
) -> None:
    """``frame_bearings`` of the rows lo..hi-1 into their rows of ``bearings`` (near,
    module, bump, wall): ``ang`` the arctan2 of ``frame_chunk``'s offsets, from ang[3 lo]."""
    kernel = _compiled.get("bearings_chunk")
    if kernel is None:
        _compile_frame_kernels()
        kernel = _compiled["bearings_chunk"]
    _, near_j, _, module_k, _, towards, bumped, _, _ = out
    kernel(lo, hi, ang, towards, poses, near_j, module_k, bumped, *bearings)


def modules_add(poses: np.ndarray, old: np.ndarray, adds: np.ndarray,
                table: tuple[Any, ...]) -> None:  # fmt: skip
    """Add the modules ``adds`` (``old``: those already in) to a ``sensing.ModuleGrid``'s
    candidate table (x0, y0, cell, nx, ny, bound, count, lists, over) and the modules' own
    nearest (dock_d, dock_k)."""
    kernel = _compiled.get("modules_add")
    if kernel is None:
        _compile_frame_kernels()
        kernel = _compiled["modules_add"]
    kernel(poses, old, adds, *table, 1e-7)


def frame_readings_small(
    poses: np.ndarray,
    docked: np.ndarray,
    radius: float,
    arena: tuple[float, float],
    normals: np.ndarray,
) -> tuple[np.ndarray, ...]:
    """``frame_readings`` of a small swarm by ``sensing.pairwise``'s rule (every pair
    measured; the least squared distance, the first robot id on ties)."""
    kernel = _compiled.get("small")
    if kernel is None:
        _compile_frame_kernels()
        kernel = _compiled["small"]
    return kernel(poses, docked, float(radius), float(arena[0]), float(arena[1]), normals)


def frame_bearings(
    ang: np.ndarray,
    towards: np.ndarray,
    poses: np.ndarray,
    near_j: np.ndarray,
    module_k: np.ndarray,
    bumped: np.ndarray,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(near, module, bump, wall) bearings from ``frame_readings``' angles (``ang``: the
    arctan2 of its offsets, in its order): ``lattice.wrap_array(angle - phi)`` to the bit,
    0 where there is no pick."""
    kernel = _compiled.get("bearings")
    if kernel is None:
        _compile_frame_kernels()
        kernel = _compiled["bearings"]
    return kernel(ang, towards, poses, near_j, module_k, bumped)


def module_grid(
    xy: np.ndarray, cell: float
) -> tuple[float, float, int, int, np.ndarray, np.ndarray]:
    """(x0, y0, nx, ny, start, order): the points ``xy`` bucketed in square cells of side
    ``cell`` from (x0, y0); cell (cx, cy) holds ``order[start[c]:start[c + 1]]``, c = cx *
    ny + cy, in ascending order."""
    kernel = _compiled.get("grid")
    if kernel is None:
        _compile_frame_kernels()
        kernel = _compiled["grid"]
    return kernel(np.ascontiguousarray(xy, dtype=np.float64), float(cell))


def load_frame_kernels() -> None:
    """Import numba and load the frame's kernels (from the disk cache; compiled the first
    time): a run of a large swarm calls this while it is set up, not in its first tick."""
    if "chunk" not in _compiled:
        _compile_frame_kernels()


def within(grid: tuple[Any, ...], i: int, radius: float) -> np.ndarray:
    """Ids of the points within ``radius`` of point i (hypot's distance), i itself left out,
    ascending; ``grid``: ``module_grid``'s buckets of the points, with their x and y."""
    kernel = _compiled.get("within")
    if kernel is None:
        _compile_frame_kernels()
        kernel = _compiled["within"]
    return kernel(*grid, int(i), float(radius))


def _compile_frame_kernels() -> None:
    """Compile (or load from the disk cache) the frame's kernels into ``_compiled``. The
    kernels call their helpers as module globals: numba caches a function that calls
    another through a global, where one calling it through a closure cell is compiled
    again in every process."""
    global _nb_bucket, _nb_consider, _nb_near_module, _nb_wrap, _nb_offsets
    global _nb_cell, _nb_span, _nb_candidates, _nb_readings, _nb_bearings_row
    import numba

    @numba.njit(cache=True, nogil=True)
    def bucket(
        x: np.ndarray, y: np.ndarray, cell: float
    ) -> tuple[float, float, int, int, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        # A counting sort of the points by cell (stable: a cell's points stay ascending).
        m = x.shape[0]
        x0 = x.min()
        y0 = y.min()
        gx = np.empty(m, dtype=np.intp)
        gy = np.empty(m, dtype=np.intp)
        for i in range(m):
            gx[i] = int((x[i] - x0) / cell)
            gy[i] = int((y[i] - y0) / cell)
        nx = gx.max() + 1
        ny = gy.max() + 1
        start = np.zeros(nx * ny + 1, dtype=np.intp)
        for i in range(m):
            start[gx[i] * ny + gy[i] + 1] += 1
        for c in range(nx * ny):
            start[c + 1] += start[c]
        fill = start[:-1].copy()
        order = np.empty(m, dtype=np.intp)
        for i in range(m):
            c = gx[i] * ny + gy[i]
            order[fill[c]] = i
            fill[c] += 1
        return x0, y0, nx, ny, start, order, gx, gy

    @numba.njit(cache=True, nogil=True)
    def grid(xy: np.ndarray, cell: float) -> tuple[float, float, int, int, np.ndarray, np.ndarray]:
        if xy.shape[0] == 0:
            return 0.0, 0.0, 0, 0, np.zeros(1, dtype=np.intp), np.zeros(0, dtype=np.intp)
        x, y = xy[:, 0].copy(), xy[:, 1].copy()
        x0, y0, nx, ny, start, order, _, _ = _nb_bucket(x, y, cell)
        return x0, y0, nx, ny, start, order

    @numba.njit(cache=True, nogil=True, inline="always")
    def consider(
        poses: np.ndarray, i: int, k: int, best: float, best2: float, bk: int
    ) -> tuple[float, float, int]:  # fmt: skip
        # ``_nearest_module``'s comparison: np.hypot's distance, ties to the smaller id. A
        # squared distance clearly above the best's cannot tie it: hypot only when close.
        if k == i:
            return best, best2, bk
        dx = poses[k, 0] - poses[i, 0]
        dy = poses[k, 1] - poses[i, 1]
        d2 = dx * dx + dy * dy
        if d2 > best2 * (1.0 + 1e-12):
            return best, best2, bk
        h = np.hypot(dx, dy)
        if h < best or (h == best and k < bk):
            return h, d2, k
        return best, best2, bk

    @numba.njit(cache=True, nogil=True, inline="always")
    def span(
        v: float, v0: float, cell: float, other: float, reach: float, lo: int, hi: int, m: int
    ) -> tuple[int, int]:  # fmt: skip
        # The cells lo..hi (of 0..m-1) along one axis whose boxes come within ``reach`` of
        # v, the other axis' gap to the box being ``other`` (all of them while reach is inf).
        lo, hi = max(lo, 0), min(hi, m - 1)
        if other > reach:
            return 0, -1
        if reach < np.inf:
            h = np.sqrt(reach * reach - other * other)
            lo = max(lo, int(np.floor((v - h - v0) / cell)) - 1)
            hi = min(hi, int(np.floor((v + h - v0) / cell)) + 1)
        return lo, hi

    @numba.njit(cache=True, nogil=True, inline="always")
    def cell_modules(
        poses: np.ndarray, i: int, ids: np.ndarray, start: np.ndarray, order: np.ndarray,
        cx: int, cy: int, ny: int, ex: float, yi: float, y0: float, cell: float, tol: float,
        best: float, best2: float, bk: int,
    ) -> tuple[float, float, int]:  # fmt: skip
        # A cell's modules, if its box could hold one as near as the best so far.
        ey = max(y0 + cy * cell - yi, yi - (y0 + (cy + 1) * cell), 0.0)
        if ex * ex + ey * ey > (best + tol) * (best + tol):
            return best, best2, bk
        c = cx * ny + cy
        for q in range(start[c], start[c + 1]):
            best, best2, bk = _nb_consider(poses, i, ids[order[q]], best, best2, bk)
        return best, best2, bk

    @numba.njit(cache=True, nogil=True)
    def near_module(
        poses: np.ndarray, i: int, ids: np.ndarray, brute: bool, x0: float, y0: float,
        cell: float, nx: int, ny: int, start: np.ndarray, order: np.ndarray,
    ) -> tuple[int, float]:  # fmt: skip
        # The nearest module other than i (-1: none) and its np.hypot distance.
        best = np.inf
        best2 = np.inf
        bk = -1
        if brute:  # the least squared distance first: hypot only for its near-ties
            for k in ids:
                if k != i:
                    dx = poses[k, 0] - poses[i, 0]
                    dy = poses[k, 1] - poses[i, 1]
                    best2 = min(best2, dx * dx + dy * dy)
            cap = best2
            for k in ids:
                best, cap, bk = _nb_consider(poses, i, k, best, cap, bk)
            return bk, best
        # Rings of cells around the robot's cell, clipped to the grid, nearest first (a
        # ring r is at least (r - 1) cells away); a cell is opened only if its box could
        # hold a module as near as the best so far (tol: the cells' rounding).
        xi, yi = poses[i, 0], poses[i, 1]
        px = int(np.floor(min(max((xi - x0) / cell, -1e6), 1e6)))
        py = int(np.floor(min(max((yi - y0) / cell, -1e6), 1e6)))
        r = max(0, -px, px - (nx - 1), -py, py - (ny - 1))
        last = max(px, nx - 1 - px, py, ny - 1 - py)
        tol = 1e-7
        while r <= last:
            if bk >= 0 and (r - 1) * cell - tol > best:
                break
            # The ring's two side columns and its bottom and top rows, each cut to the
            # cells whose boxes come within the best so far.
            for side in range(2 if r > 0 else 1):
                cx = px - r if side == 0 else px + r
                if cx < 0 or cx >= nx:
                    continue
                ex = max(x0 + cx * cell - xi, xi - (x0 + (cx + 1) * cell), 0.0)
                lo, hi = _nb_span(yi, y0, cell, ex, best + tol, py - r, py + r, ny)
                for cy in range(lo, hi + 1):
                    best, best2, bk = _nb_cell(poses, i, ids, start, order, cx, cy, ny,
                                               ex, yi, y0, cell, tol, best, best2, bk)
            for cy in (py - r, py + r):
                if cy < 0 or cy >= ny or r == 0:  # ring 0 is its one side column
                    continue
                ey = max(y0 + cy * cell - yi, yi - (y0 + (cy + 1) * cell), 0.0)
                lo, hi = _nb_span(xi, x0, cell, ey, best + tol, px - r + 1, px + r - 1, nx)
                for cx in range(lo, hi + 1):
                    ex = max(x0 + cx * cell - xi, xi - (x0 + (cx + 1) * cell), 0.0)
                    best, best2, bk = _nb_cell(poses, i, ids, start, order, cx, cy, ny,
                                               ex, yi, y0, cell, tol, best, best2, bk)
            r += 1
        return bk, best

    @numba.njit(cache=True, nogil=True, inline="always")
    def readings(
        poses: np.ndarray, i: int, near_j: np.ndarray, module_k: np.ndarray, width: float,
        height: float, normals: np.ndarray, wall_d: np.ndarray, towards: np.ndarray,
        bumped: np.ndarray, y: np.ndarray, x: np.ndarray, e: int,
    ) -> int:  # fmt: skip
        # Robot i's offsets (dy, dx) for arctan2 from y[e], x[e] on (its picks', its bump's),
        # its wall and its bump flag (set only when bumped); returns the next free slot.
        xi, yi = poses[i, 0], poses[i, 1]
        for j in (near_j[i], module_k[i]):
            if j >= 0:
                y[e] = poses[j, 1] - yi
                x[e] = poses[j, 0] - xi
                e += 1
        # ``wall_distance``'s expressions.
        east = width - xi
        north = height - yi
        gx = min(xi, east)
        gy = min(yi, north)
        if gx <= gy:
            wall_d[i] = gx
            towards[i] = 0.0 if east <= xi else np.pi
        else:
            wall_d[i] = gy
            towards[i] = np.pi / 2 if north <= yi else -np.pi / 2
        ny_, nx_ = normals[i, 1], normals[i, 0]
        if ny_ != 0.0 or nx_ != 0.0 or np.signbit(ny_) or np.signbit(nx_):
            bumped[i] = True
            y[e] = ny_
            x[e] = nx_
            e += 1
        return e

    @numba.njit(cache=True, nogil=True)
    def offsets(
        poses: np.ndarray, near_j: np.ndarray, module_k: np.ndarray, width: float,
        height: float, normals: np.ndarray,
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:  # fmt: skip
        # The picks' offsets (dy, dx) for arctan2, robot by robot; the walls and the bumps.
        n = poses.shape[0]
        wall_d = np.empty(n)
        towards = np.empty(n)
        bumped = np.zeros(n, dtype=np.bool_)
        y = np.empty(3 * n)
        x = np.empty(3 * n)
        e = 0
        for i in range(n):
            e = _nb_readings(poses, i, near_j, module_k, width, height, normals, wall_d,
                             towards, bumped, y, x, e)  # fmt: skip
        return wall_d, towards, bumped, y[:e], x[:e]

    @numba.njit(cache=True, nogil=True)
    def prep(
        poses: np.ndarray, free: np.ndarray, bounds: np.ndarray, cell: float
    ) -> tuple[int, int, np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray,
               np.ndarray, np.ndarray, np.ndarray]:  # fmt: skip
        # The free robots' cell list (``nearest``'s) and, chunk by chunk (robots
        # bounds[k]..bounds[k+1]-1), its free robots' places in cell order (``fseq``
        # from ``fstart[k]``): a chunk visits them in that order, nearby robots' data close
        # in memory.
        f = free.shape[0]
        chunks = bounds.shape[0] - 1
        fstart = np.zeros(chunks + 1, dtype=np.intp)
        fseq = np.empty(f, dtype=np.intp)
        if f == 0:
            z = np.zeros(1, dtype=np.intp)
            e = np.zeros(0)
            return 0, 0, z, z, z, z, e, e, fseq, fstart
        fx = np.empty(f)
        fy = np.empty(f)
        for q in range(f):
            fx[q] = poses[free[q], 0]
            fy[q] = poses[free[q], 1]
        extent = max(fx.max() - fx.min(), fy.max() - fy.min())
        cell = max(cell, extent / (2.0 * np.sqrt(f)))  # at most about 4 f cells
        _, _, nx, ny, start, order, gx, gy = _nb_bucket(fx, fy, cell)
        which = np.empty(f, dtype=np.intp)  # each free robot's chunk (free is ascending)
        k = 0
        for q in range(f):
            while free[q] >= bounds[k + 1]:
                k += 1
            which[q] = k
            fstart[k + 1] += 1
        for k in range(chunks):
            fstart[k + 1] += fstart[k]
        fill = fstart[:-1].copy()
        for t in range(f):
            k = which[order[t]]
            fseq[fill[k]] = t
            fill[k] += 1
        return nx, ny, start, order, gx, gy, fx[order], fy[order], fseq, fstart

    @numba.njit(cache=True, nogil=True)
    def chunk(
        k: int, lo: int, hi: int, poses: np.ndarray, radius: float, nx: int, ny: int,
        start: np.ndarray, order: np.ndarray, gx: np.ndarray, gy: np.ndarray, sx: np.ndarray,
        sy: np.ndarray, fseq: np.ndarray, fstart: np.ndarray, free: np.ndarray,
        docked: np.ndarray, width: float, height: float, normals: np.ndarray,
        ids: np.ndarray, brute: bool, mx0: float, my0: float, mcell: float, mnx: int,
        mny: int, mstart: np.ndarray, morder: np.ndarray, cand: tuple, dock_d: np.ndarray,
        dock_k: np.ndarray, near_d: np.ndarray, near_j: np.ndarray, module_d: np.ndarray,
        module_k: np.ndarray, wall_d: np.ndarray, towards: np.ndarray, bumped: np.ndarray,
        y: np.ndarray, x: np.ndarray,
    ) -> int:  # fmt: skip
        # Chunk k of a frame, the robots lo..hi-1: first its free robots in cell order,
        # each one's nearest free robot (the cell list of ``prep``, ``nearest``'s rule)
        # and nearest module (from its cell's candidates, else the ring search); then all
        # its robots in id order: a module's nearest module (from the modules' own
        # table), the wall, and the offsets (dy, dx) for arctan2 from y[3 lo], x[3 lo] on;
        # returns how many. Writes only those rows and that stretch of y and x: chunks
        # can run in two threads at once.
        r2 = radius * radius * (1.0 + 1e-9)  # clearly farther: no square root needed
        cx0, cy0, cc, cnx, cny, count, lists, over = cand
        pairs = free.shape[0] >= 2
        have = ids.shape[0] > 0
        for p in range(fstart[k], fstart[k + 1]):
            t = fseq[p]
            q = order[t]
            i = free[q]
            near_d[i] = np.inf
            near_j[i] = -1
            if pairs:
                xa, ya = sx[t], sy[t]
                bd = np.inf
                bb = -1
                ylo = max(gy[q] - 1, 0)
                yhi = min(gy[q] + 1, ny - 1)
                for cx in range(max(gx[q] - 1, 0), min(gx[q] + 2, nx)):
                    # A row's three cells lie next to each other in cell order.
                    for c in range(start[cx * ny + ylo], start[cx * ny + yhi + 1]):
                        if c == t:
                            continue
                        dx = sx[c] - xa
                        dy = sy[c] - ya
                        d2 = dx * dx + dy * dy
                        if d2 > r2:
                            continue
                        d = np.sqrt(d2)
                        b = order[c]
                        if d <= radius and (d < bd or (d == bd and b < bb)):
                            bd = d
                            bb = b
                if bb >= 0:
                    near_d[i] = bd
                    near_j[i] = free[bb]
            module_d[i] = np.inf
            module_k[i] = -1
            if have and not brute:  # np.hypot(poses[m] - poses[i]) is the distance
                m, h = _nb_candidates(poses, i, cx0, cy0, cc, cnx, cny, count, lists, over)
                if m == -2:
                    m, h = _nb_near_module(poses, i, ids, brute, mx0, my0, mcell, mnx, mny,
                                           mstart, morder)  # fmt: skip
                module_k[i] = m
                module_d[i] = h - 0.5
        e = 3 * lo
        for i in range(lo, hi):
            if have and brute and not docked[i]:  # a few modules: all measured, in id order
                m, h = _nb_near_module(poses, i, ids, brute, mx0, my0, mcell, mnx, mny,
                                       mstart, morder)  # fmt: skip
                module_k[i] = m
                module_d[i] = h - 0.5
            if docked[i]:
                near_d[i] = np.inf
                near_j[i] = -1
                m = dock_k[i]  # a module's nearest other module: fixed with the modules
                if m < 0:  # the only module: none other to sense (its offset to itself)
                    module_k[i] = i
                    module_d[i] = np.inf
                else:
                    module_k[i] = m
                    module_d[i] = dock_d[i] - 0.5
            bumped[i] = False
            e = _nb_readings(poses, i, near_j, module_k, width, height, normals, wall_d,
                             towards, bumped, y, x, e)  # fmt: skip
        return e - 3 * lo

    @numba.njit(cache=True, nogil=True)
    def candidates(
        poses: np.ndarray, i: int, x0: float, y0: float, cc: float, nx: int, ny: int,
        count: np.ndarray, lists: np.ndarray, over: np.ndarray,
    ) -> tuple[int, float]:  # fmt: skip
        # A free robot's nearest module (and its distance) among its cell's candidates
        # (every module that could be the nearest of a point in the cell: ``modules_add``);
        # -2 where there is no table (nx 0), the robot is outside it or its cell's list
        # overflowed: the ring search decides.
        if nx == 0:
            return -2, np.inf
        fx = np.floor((poses[i, 0] - x0) / cc)
        fy = np.floor((poses[i, 1] - y0) / cc)
        if not (0.0 <= fx < nx and 0.0 <= fy < ny):
            return -2, np.inf
        c = int(fx) * ny + int(fy)
        if over[c]:
            return -2, np.inf
        best = np.inf
        best2 = np.inf
        bk = -1
        for q in range(count[c]):
            best, best2, bk = _nb_consider(poses, i, lists[c, q], best, best2, bk)
        return bk, best

    @numba.njit(cache=True, nogil=True)
    def modules_add(
        poses: np.ndarray, old: np.ndarray, adds: np.ndarray, x0: float, y0: float,
        cc: float, nx: int, ny: int, bound: np.ndarray, count: np.ndarray,
        lists: np.ndarray, over: np.ndarray, dock_d: np.ndarray, dock_k: np.ndarray,
        tol: float,
    ) -> None:  # fmt: skip
        # Add the modules ``adds`` to the candidate table and to the modules' own nearest
        # (``old``: the modules already in). A cell's bound is the least, over its modules,
        # of the farthest point of its box from the module: no point of the box is farther
        # from its nearest module. A module whose box distance is within the bound (and
        # the cells' rounding, tol) may be some point's nearest: it is a candidate; those
        # beyond a lowered bound are dropped. The nearest of a module: np.hypot's least,
        # ties to the smaller id, as ``consider``'s.
        m_old = old.shape[0]
        mods = np.empty(m_old + adds.shape[0], dtype=np.intp)
        mods[:m_old] = old
        total = m_old
        cap = lists.shape[1]
        for a in range(adds.shape[0]):
            m = adds[a]
            mx, my = poses[m, 0], poses[m, 1]
            dock_d[m] = np.inf
            dock_k[m] = -1
            for q in range(total):
                j = mods[q]
                h = np.hypot(poses[j, 0] - mx, poses[j, 1] - my)
                if h < dock_d[m] or (h == dock_d[m] and j < dock_k[m]):
                    dock_d[m] = h
                    dock_k[m] = j
                h = np.hypot(mx - poses[j, 0], my - poses[j, 1])
                if h < dock_d[j] or (h == dock_d[j] and m < dock_k[j]):
                    dock_d[j] = h
                    dock_k[j] = m
            mods[total] = m
            total += 1
            for cx in range(nx):
                bx0 = x0 + cx * cc
                bx1 = x0 + (cx + 1) * cc
                ex = max(bx0 - mx, mx - bx1, 0.0)
                fx = max(mx - bx0, bx1 - mx)
                for cy in range(ny):
                    c = cx * ny + cy
                    by0 = y0 + cy * cc
                    by1 = y0 + (cy + 1) * cc
                    ey = max(by0 - my, my - by1, 0.0)
                    u = bound[c] + tol
                    if ex * ex + ey * ey > u * u:
                        continue
                    fy = max(my - by0, by1 - my)
                    far = np.sqrt(fx * fx + fy * fy)
                    if far < bound[c]:
                        bound[c] = far
                        u = far + tol
                        keep = 0
                        for q in range(count[c]):
                            j = lists[c, q]
                            jx = max(bx0 - poses[j, 0], poses[j, 0] - bx1, 0.0)
                            jy = max(by0 - poses[j, 1], poses[j, 1] - by1, 0.0)
                            if jx * jx + jy * jy <= u * u:
                                lists[c, keep] = j
                                keep += 1
                        count[c] = keep
                    if count[c] < cap:
                        lists[c, count[c]] = m
                        count[c] += 1
                    else:
                        over[c] = True

    @numba.njit(cache=True, nogil=True, inline="always")
    def bearings_row(
        poses: np.ndarray, i: int, near_j: np.ndarray, module_k: np.ndarray,
        bumped: np.ndarray, towards: np.ndarray, ang: np.ndarray, e: int, near: np.ndarray,
        module: np.ndarray, bump: np.ndarray, wall: np.ndarray,
    ) -> int:  # fmt: skip
        # Robot i's bearings from the arctan2 of its offsets from ang[e] on (its picks', its
        # bump's) and its wall direction; returns the next offset's index. A robot without a
        # pick keeps that row as it was.
        p = poses[i, 2]
        if near_j[i] >= 0:
            near[i] = _nb_wrap(ang[e] - p)
            e += 1
        if module_k[i] >= 0:
            module[i] = _nb_wrap(ang[e] - p)
            e += 1
        if bumped[i]:
            bump[i] = _nb_wrap(ang[e] - p)
            e += 1
        else:  # arctan2(+0, +0) is +0
            bump[i] = _nb_wrap(0.0 - p)
        wall[i] = _nb_wrap(towards[i] - p)
        return e

    @numba.njit(cache=True, nogil=True)
    def bearings_chunk(
        lo: int, hi: int, ang: np.ndarray, towards: np.ndarray, poses: np.ndarray,
        near_j: np.ndarray, module_k: np.ndarray, bumped: np.ndarray, near: np.ndarray,
        module: np.ndarray, bump: np.ndarray, wall: np.ndarray,
    ) -> None:  # fmt: skip
        # ``bearings`` of the rows lo..hi-1, their angles from ang[3 lo] on.
        e = 3 * lo
        for i in range(lo, hi):
            near[i] = 0.0
            module[i] = 0.0
            e = _nb_bearings_row(poses, i, near_j, module_k, bumped, towards, ang, e, near,
                                 module, bump, wall)  # fmt: skip

    @numba.njit(cache=True, nogil=True)
    def small(
        poses: np.ndarray, docked: np.ndarray, radius: float, width: float, height: float,
        normals: np.ndarray,
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray,
               np.ndarray, np.ndarray, np.ndarray]:  # fmt: skip
        # ``sensing.pairwise``'s rule: the least squared distance of the row (the first on
        # ties, as argmin), then its square root; every pair measured.
        n = poses.shape[0]
        near_d = np.full(n, np.inf)
        near_j = np.full(n, -1, dtype=np.intp)
        module_d = np.full(n, np.inf)
        module_k = np.full(n, -1, dtype=np.intp)
        for i in range(n):
            xi, yi = poses[i, 0], poses[i, 1]
            bf = np.inf
            bj = -1
            bm = np.inf
            bk = -1
            for j in range(n):
                if j == i:
                    continue
                dx = poses[j, 0] - xi
                dy = poses[j, 1] - yi
                d2 = dx * dx + dy * dy
                if docked[j]:
                    if d2 < bm:
                        bm = d2
                        bk = j
                elif d2 < bf:
                    bf = d2
                    bj = j
            if bj >= 0 and not docked[i]:
                d = np.sqrt(bf)
                if d <= radius:
                    near_d[i] = d
                    near_j[i] = bj
            if bk >= 0:
                module_d[i] = np.sqrt(bm) - 0.5
                module_k[i] = bk
        wall_d, towards, bumped, y, x = _nb_offsets(poses, near_j, module_k, width, height,
                                                    normals)  # fmt: skip
        return near_d, near_j, module_d, module_k, wall_d, towards, bumped, y, x

    @numba.njit(cache=True, nogil=True, inline="always")
    def wrap(a: float) -> float:
        # ``(a + pi) % (2 pi) - pi`` to the bit: the remainder of a value within one turn
        # of [0, 2 pi) is one exact add or subtract (fmod is exact); else the remainder.
        two_pi = 2.0 * np.pi
        v = a + np.pi
        if v < 0.0:
            r = v + two_pi if v >= -two_pi else v % two_pi
        elif v < two_pi:
            r = v
        elif v < 2.0 * two_pi:
            r = v - two_pi
        else:
            r = v % two_pi
        return r - np.pi

    @numba.njit(cache=True, nogil=True)
    def bearings(
        ang: np.ndarray, towards: np.ndarray, poses: np.ndarray, near_j: np.ndarray,
        module_k: np.ndarray, bumped: np.ndarray,
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:  # fmt: skip
        n = poses.shape[0]
        near = np.zeros(n)
        module = np.zeros(n)
        bump = np.empty(n)
        wall = np.empty(n)
        e = 0
        for i in range(n):
            e = _nb_bearings_row(poses, i, near_j, module_k, bumped, towards, ang, e, near,
                                 module, bump, wall)  # fmt: skip
        return near, module, bump, wall

    @numba.njit(cache=True, nogil=True)
    def within(
        x0: float, y0: float, nx: int, ny: int, start: np.ndarray, order: np.ndarray,
        cell: float, x: np.ndarray, y: np.ndarray, i: int, radius: float,
    ) -> np.ndarray:  # fmt: skip
        # The cells a disc a little larger than the radius touches; the exact test decides.
        xi, yi = x[i], y[i]
        reach = radius * (1.0 + 1e-9) + 1e-9
        lo_x = max(int(np.floor((xi - reach - x0) / cell)), 0)
        hi_x = min(int(np.floor((xi + reach - x0) / cell)), nx - 1)
        lo_y = max(int(np.floor((yi - reach - y0) / cell)), 0)
        hi_y = min(int(np.floor((yi + reach - y0) / cell)), ny - 1)
        got = np.empty(x.shape[0], dtype=np.intp)
        k = 0
        for cx in range(lo_x, hi_x + 1):
            if hi_y < lo_y:
                break
            for q in range(start[cx * ny + lo_y], start[cx * ny + hi_y + 1]):
                j = order[q]
                if j != i and np.hypot(x[j] - xi, y[j] - yi) <= radius:
                    got[k] = j
                    k += 1
        return np.sort(got[:k])

    _nb_bucket, _nb_consider = bucket, consider
    _nb_near_module, _nb_wrap, _nb_offsets = near_module, wrap, offsets
    _nb_cell, _nb_span, _nb_candidates = cell_modules, span, candidates
    _nb_readings, _nb_bearings_row = readings, bearings_row
    _compiled.update(grid=grid, prep=prep, chunk=chunk, small=small, bearings=bearings,
                     bearings_chunk=bearings_chunk, modules_add=modules_add, within=within)
