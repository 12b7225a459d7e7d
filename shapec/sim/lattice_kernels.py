"""The lattice approach planner's query as one compiled (numba) kernel, bit for bit its Python.

``plan_query`` does what ``LatticePlanner.solve`` does for an arena without static polygons
(the recruits' case at the defaults): the turn check at the start and the drive out of a
cramped start, the growing windows, each window's free / turn masks (walls, organism cells,
sensed robots), the enclosed-start fill, the backward A* with the joins to the start, and the
shortening of the path. It computes what the Python computes, float operation for float
operation and in the same order, and expands the states in the same order (a binary heap on
(f, insertion count): the same total order as ``heapq`` on the Python's tuples), so it returns
the same path, pre-dock point, status, expansions and leak flag. Where the Python's arithmetic
is not plain IEEE operations the kernel reproduces what this install computes:

* ``math.hypot`` (CPython's own correctly rounded norm, not the C library's ``hypot``) is
  ported as ``py_hypot``; ``np.hypot`` is the C library's, as numba's ``math.hypot`` is;
* ``rows @ u`` on an (k, 2) array is numpy's matrix-vector product, which OpenBLAS computes
  for k >= 2 as ``fma(x, u0, y * u1)`` (one row: plain ``x * u0 + y * u1``); ``dot_rows``
  does the same (``fma`` is LLVM's, exact on any CPU);
* ``(r + tr) ** 2`` and the other constants are computed in Python and passed in.

No fast-math (no reassociation, no contraction into fused multiply-adds beyond ``fma``).
The kernel releases the GIL. Importing this module imports numba and loads the kernel from
numba's on-disk cache (compiling it once per install): the planner imports it on its first
query.
"""

from __future__ import annotations

import math

import llvmlite.ir as lir
import numba
import numpy as np
from numba.core import cgutils, types
from numba.extending import intrinsic

_jit = numba.njit(cache=True, nogil=True)

#: Outcome codes of ``plan_query`` (``PlanStatus`` by name in the planner).
EXACT, GOAL_BLOCKED, UNREACHABLE, TIMEOUT, OFF_LATTICE = 0, 1, 2, 3, -1
#: Layout of the float parameters ``plan_query`` takes (``LatticePlanner._kernel_params``).
F_WIDTH, F_HEIGHT, F_WM, F_SLACK, F_TR, F_R, F_RES, F_MARGIN, F_TC, F_REACH = range(10)
F_TURN_R, F_RT2, F_REACH_GRID = 10, 11, 12
N_FLOATS = 13
_HALF_PI = math.pi / 2
_TWO_PI = 2.0 * math.pi
_PI = math.pi
_DBL_MIN = 2.2250738585072014e-308


@intrinsic
def fma(typingctx, a, b, c):  # type: ignore[no-untyped-def]
    """``a * b + c`` rounded once (LLVM's fused multiply-add)."""
    sig = types.float64(types.float64, types.float64, types.float64)

    def codegen(context, builder, signature, args):  # type: ignore[no-untyped-def]
        d = lir.DoubleType()
        fn = cgutils.get_or_insert_function(
            builder.module, lir.FunctionType(d, [d, d, d]), "llvm.fma.f64"
        )
        return builder.call(fn, args)

    return sig, codegen


@_jit
def _two_mul(x: float, y: float) -> tuple[float, float]:
    z = x * y
    return z, fma(x, y, -z)


@_jit
def py_hypot(x: float, y: float) -> float:
    """CPython 3.11's ``math.hypot(x, y)`` (``vector_norm``: scaled, compensated, corrected)."""
    ax, ay = abs(x), abs(y)
    if math.isinf(ax) or math.isinf(ay):
        return math.inf
    if math.isnan(ax) or math.isnan(ay):
        return math.nan
    mx = ax if ax > ay else ay
    if mx == 0.0:
        return mx
    _, max_e = math.frexp(mx)
    if max_e < -1023:  # subnormal: converted to normals first
        return _DBL_MIN * _norm(ax / _DBL_MIN, ay / _DBL_MIN, mx / _DBL_MIN)
    return _norm(ax, ay, mx)


@_jit
def _norm(ax: float, ay: float, mx: float) -> float:
    _, max_e = math.frexp(mx)
    scale = math.ldexp(1.0, -max_e)
    csum, frac1, frac2 = 1.0, 0.0, 0.0
    for v in (ax, ay):
        v *= scale  # lossless scaling
        hi, lo = _two_mul(v, v)  # lossless squaring
        s = csum + hi  # lossless addition (dl_fast_sum)
        z = s - csum
        csum = s
        frac1 += lo
        frac2 += hi - z
    h = math.sqrt(csum - 1.0 + (frac1 + frac2))
    hi, lo = _two_mul(-h, h)
    s = csum + hi
    z = s - csum
    csum = s
    frac1 += lo
    frac2 += hi - z
    v = csum - 1.0 + (frac1 + frac2)
    h += v / (2.0 * h)  # differential correction
    return h / scale


@_jit
def _nb_wrap(a: float) -> float:
    """``shapec.lattice.wrap`` compiled (its one home stays ``shapec.lattice``): Python's
    float ``%`` (fmod, then the divisor's sign)."""
    x = a + _PI
    mod = np.fmod(x, _TWO_PI)
    if mod != 0.0:
        if mod < 0.0:
            mod += _TWO_PI
    else:
        mod = 0.0
    return mod - _PI


@_jit
def quarter_turns(a: float, b: float) -> float:
    return abs(_nb_wrap(b - a)) / _HALF_PI


@_jit
def dot_rows(x: float, y: float, u0: float, u1: float, rows: int) -> float:
    """Row (x, y) of numpy's ``rows @ u`` on an array of ``rows`` rows (see the module doc)."""
    if rows == 1:
        return x * u0 + y * u1
    return fma(x, u0, y * u1)


@_jit
def rect_free(
    cx: float, cy: float, u0: float, u1: float, hl: float,
    cells: np.ndarray, robots: np.ndarray, p: np.ndarray,
) -> bool:  # fmt: skip
    """``SquareFootprint._rect_free`` without static polygons."""
    n0, n1 = -u1, u0
    hw = 0.5
    ex = hl * abs(u0) + hw * abs(n0)
    ey = hl * abs(u1) + hw * abs(n1)
    wm, width, height = p[F_WM], p[F_WIDTH], p[F_HEIGHT]
    if cx - ex < wm or cx + ex > width - wm or cy - ey < wm or cy + ey > height - wm:
        return False
    nc = cells.shape[0]
    if nc:
        bx, by = ex + 0.5, ey + 0.5
        near = 0
        for c in range(nc):
            if abs(cells[c, 0] - cx) < bx and abs(cells[c, 1] - cy) < by:
                near += 1
        if near:
            s = p[F_SLACK]
            lim_u = hl + 0.5 * (abs(u0) + abs(u1)) - s
            lim_n = hw + 0.5 * (abs(n0) + abs(n1)) - s
            lim_x = 0.5 + ex - s
            lim_y = 0.5 + ey - s
            for c in range(nc):
                dx, dy = cells[c, 0] - cx, cells[c, 1] - cy
                if not (abs(dx) < bx and abs(dy) < by):
                    continue
                if abs(dot_rows(dx, dy, u0, u1, near)) >= lim_u:
                    continue
                if abs(dot_rows(dx, dy, n0, n1, near)) >= lim_n:
                    continue
                if abs(dx) >= lim_x or abs(dy) >= lim_y:
                    continue
                return False
    nr = robots.shape[0]
    if nr:
        r = p[F_R]
        rr = r * r
        for k in range(nr):
            dx, dy = robots[k, 0] - cx, robots[k, 1] - cy
            qa = max(abs(dot_rows(dx, dy, u0, u1, nr)) - hl, 0.0)
            qb = max(abs(dot_rows(dx, dy, n0, n1, nr)) - hw, 0.0)
            if qa * qa + qb * qb < rr:
                return False
    return True


@_jit
def segment_free(
    ax: float, ay: float, bx: float, by: float,
    cells: np.ndarray, robots: np.ndarray, skip_start: float, p: np.ndarray,
) -> bool:  # fmt: skip
    """``SquareFootprint.segment_free`` without static polygons."""
    d0, d1 = bx - ax, by - ay
    length = py_hypot(d0, d1)
    if length < 1e-9:
        return True
    u0, u1 = d0 / length, d1 / length
    back = min(skip_start, length)
    cx = ax + u0 * (back + length) / 2.0
    cy = ay + u1 * (back + length) / 2.0
    return rect_free(cx, cy, u0, u1, (length - back) / 2.0 + 0.5, cells, robots, p)


@_jit
def turn_free(x: float, y: float, cells: np.ndarray, robots: np.ndarray, p: np.ndarray) -> bool:
    """``SquareFootprint.turn_free`` without static polygons."""
    tr, wm = p[F_TR], p[F_WM]
    if x - tr < wm or y - tr < wm or x + tr > p[F_WIDTH] - wm or y + tr > p[F_HEIGHT] - wm:
        return False
    tt = tr * tr
    for c in range(cells.shape[0]):
        qx = max(abs(cells[c, 0] - x) - 0.5, 0.0)
        qy = max(abs(cells[c, 1] - y) - 0.5, 0.0)
        if qx * qx + qy * qy < tt:
            return False
    r = p[F_TURN_R]
    for k in range(robots.shape[0]):  # noqa: SIM110 (numba compiles no generators)
        if math.hypot(robots[k, 0] - x, robots[k, 1] - y) < r:
            return False
    return True


@_jit
def straight_out(
    sx: float, sy: float, phi: float, cells: np.ndarray, robots: np.ndarray, p: np.ndarray
) -> tuple[bool, float, float]:
    """``SquareFootprint.straight_out``: (found, x, y)."""
    u0, u1 = math.cos(phi), math.sin(phi)
    for dist in (0.25, 0.5, 0.75, 1.0, 1.25, 1.5, 2.0):
        for sign in (1.0, -1.0):
            k = sign * dist
            qx, qy = sx + k * u0, sy + k * u1
            if turn_free(qx, qy, cells, robots, p) and segment_free(
                sx, sy, qx, qy, cells, robots, 0.3, p
            ):
                return True, qx, qy
    return False, sx, sy


@_jit
def grid_masks(
    ox: float, oy: float, nx: int, ny: int, cells: np.ndarray, robots: np.ndarray,
    p: np.ndarray, block_free: np.ndarray, block_turn: np.ndarray,
) -> tuple[np.ndarray, np.ndarray, bool]:  # fmt: skip
    """``_Grid``'s free and turn (and free) masks of one window; False when an organism cell
    is off the planner's lattice."""
    res, wm, tr = p[F_RES], p[F_WM], p[F_TR]
    width, height = p[F_WIDTH], p[F_HEIGHT]
    xs = np.empty(nx)
    ys = np.empty(ny)
    for i in range(nx):
        xs[i] = ox + res * float(i)
    for j in range(ny):
        ys[j] = oy + res * float(j)
    free = np.empty((ny, nx), dtype=np.bool_)
    turn = np.empty((ny, nx), dtype=np.bool_)
    for j in range(ny):
        y = ys[j]
        fy = wm <= y - 0.5 and height - wm >= y + 0.5
        ty = y - tr >= wm and y + tr <= height - wm
        for i in range(nx):
            x = xs[i]
            free[j, i] = fy and wm <= x - 0.5 and width - wm >= x + 0.5
            turn[j, i] = ty and x - tr >= wm and x + tr <= width - wm
    nc = cells.shape[0]
    if nc:
        k = (block_free.shape[0] - 1) // 2
        for c in range(nc):
            fi = (cells[c, 0] - ox) / res
            fj = (cells[c, 1] - oy) / res
            ci, cj = np.rint(fi), np.rint(fj)
            if abs(fi - ci) > 1e-6 or abs(fj - cj) > 1e-6:
                return free, turn, False
        for c in range(nc):
            ci = int(np.rint((cells[c, 0] - ox) / res))
            cj = int(np.rint((cells[c, 1] - oy) / res))
            if not (ci >= -k and ci < nx + k and cj >= -k and cj < ny + k):
                continue
            for dj in range(2 * k + 1):
                jj = cj + dj - k
                if jj < 0 or jj >= ny:
                    continue
                for di in range(2 * k + 1):
                    ii = ci + di - k
                    if ii < 0 or ii >= nx:
                        continue
                    if block_free[dj, di]:
                        free[jj, ii] = False
                    if block_turn[dj, di]:
                        turn[jj, ii] = False
    r = p[F_R]
    rr = r * r
    rt2 = p[F_RT2]
    reach = p[F_REACH_GRID]
    for k in range(robots.shape[0]):
        rx, ry = robots[k, 0], robots[k, 1]
        i0 = max(int((rx - reach - ox) / res), 0)
        i1 = min(int((rx + reach - ox) / res) + 2, nx)
        j0 = max(int((ry - reach - oy) / res), 0)
        j1 = min(int((ry + reach - oy) / res) + 2, ny)
        if i0 >= i1 or j0 >= j1:
            continue
        for j in range(j0, j1):
            dy = abs(ys[j] - ry)
            qy = max(dy - 0.5, 0.0)
            for i in range(i0, i1):
                dx = abs(xs[i] - rx)
                qx = max(dx - 0.5, 0.0)
                if not (qx * qx + qy * qy >= rr):
                    free[j, i] = False
                if not (dx * dx + dy * dy >= rt2):
                    turn[j, i] = False
    for j in range(ny):
        for i in range(nx):
            turn[j, i] = turn[j, i] and free[j, i]
    return free, turn, True


@_jit
def wall_free(ox: float, oy: float, i: int, j: int, p: np.ndarray) -> bool:
    """``_Grid.wall_free``."""
    res, wm = p[F_RES], p[F_WM]
    x, y = ox + i * res, oy + j * res
    return (
        wm <= x - 0.5
        and x - 0.5 <= p[F_WIDTH] - wm - 1.0
        and wm <= y - 0.5
        and y - 0.5 <= p[F_HEIGHT] - wm - 1.0
    )


_STEP_I = (1, 0, -1, 0)  # AXIS_STEPS: +x, +y, -x, -y
_STEP_J = (0, 1, 0, -1)


@_jit
def _joins(
    ox: float, oy: float, nx: int, ny: int, free: np.ndarray, turn: np.ndarray,
    sx: float, sy: float, cells: np.ndarray, robots: np.ndarray, p: np.ndarray,
    axis: np.ndarray,
) -> list[int]:  # fmt: skip
    """``LatticePlanner._joins``: the states (as indices) the start joins the lattice at."""
    res, reach = p[F_RES], p[F_REACH]
    i0 = max(math.floor((sx - reach - ox) / res), 0)
    i1 = min(math.ceil((sx + reach - ox) / res) + 1, nx)
    j0 = max(math.floor((sy - reach - oy) / res), 0)
    j1 = min(math.ceil((sy + reach - oy) / res) + 1, ny)
    out = [0]
    out.pop()
    for j in range(j0, j1):
        for i in range(i0, i1):
            px, py = ox + i * res, oy + j * res
            dist = py_hypot(px - sx, py - sy)
            if dist > reach or not free[j, i]:
                continue
            if not segment_free(sx, sy, px, py, cells, robots, 0.3, p):
                continue
            base = (j * nx + i) * 4
            if dist < 1e-6 or turn[j, i]:
                for hd in range(4):
                    out.append(base + hd)
                continue
            ang = math.atan2(py - sy, px - sx)
            for hd in range(4):
                if abs(_nb_wrap(ang - axis[hd])) < 0.05:
                    out.append(base + hd)
    return out


@_jit
def _start_enclosed(
    ox: float, oy: float, nx: int, ny: int, free: np.ndarray, turn: np.ndarray,
    sx: float, sy: float, goal: int, cells: np.ndarray, robots: np.ndarray, p: np.ndarray,
    axis: np.ndarray, bound: int,
) -> bool:  # fmt: skip
    """``LatticePlanner._start_enclosed``."""
    seen = np.zeros(nx * ny * 4, dtype=np.bool_)
    stack = _joins(ox, oy, nx, ny, free, turn, sx, sy, cells, robots, p, axis)
    count = 0
    for st in stack:
        if not seen[st]:
            seen[st] = True
            count += 1
    # The Python's stack is its seen set listed (a set's order); the answer does not depend
    # on the order the fill visits the states in (see the planner's docstring).
    dedup = [0]
    dedup.pop()
    for st in stack:
        if seen[st]:
            dedup.append(st)
            seen[st] = False
    for st in dedup:
        seen[st] = True
    stack = dedup
    nexts = np.empty(3, dtype=np.int64)
    while len(stack):
        st = stack.pop()
        if st == goal:
            return False
        hd = st % 4
        cell = st // 4
        i, j = cell % nx, cell // nx
        ni, nj = i + _STEP_I[hd], j + _STEP_J[hd]
        m = 0
        if 0 <= ni < nx and 0 <= nj < ny:
            if free[nj, ni]:
                nexts[m] = (nj * nx + ni) * 4 + hd
                m += 1
        elif wall_free(ox, oy, ni, nj, p):
            return False
        if turn[j, i]:
            nexts[m] = cell * 4 + (hd + 1) % 4
            nexts[m + 1] = cell * 4 + (hd + 3) % 4
            m += 2
        for q in range(m):
            nst = nexts[q]
            if not seen[nst]:
                seen[nst] = True
                count += 1
                stack.append(nst)
        if count > bound:
            return False
    return True


@_jit
def _heap_less(f: np.ndarray, c: np.ndarray, a: int, b: int) -> bool:
    return f[a] < f[b] or (f[a] == f[b] and c[a] < c[b])


@_jit
def _heap_swap(
    hf: np.ndarray, hc: np.ndarray, hg: np.ndarray, hs: np.ndarray, a: int, b: int
) -> None:
    # The open heap's four arrays swap entries a and b together.
    hf[a], hf[b] = hf[b], hf[a]
    hc[a], hc[b] = hc[b], hc[a]
    hg[a], hg[b] = hg[b], hg[a]
    hs[a], hs[b] = hs[b], hs[a]


@_jit
def _search(
    ox: float, oy: float, nx: int, ny: int, free: np.ndarray, turn: np.ndarray,
    sx: float, sy: float, sphi: float, goal: int, cells: np.ndarray, robots: np.ndarray,
    p: np.ndarray, axis: np.ndarray, effort: int, max_expansions: int,
) -> tuple[np.ndarray, int, bool]:  # fmt: skip
    """``LatticePlanner._search``: (the states from the entry node to the goal, empty when
    none; the expansions so far; leaked)."""
    res, tc, reach = p[F_RES], p[F_TC], p[F_REACH]
    n_states = nx * ny * 4
    best_g = np.full(n_states, np.inf)
    nxt = np.full(n_states, -1, dtype=np.int64)
    joins = np.zeros(nx * ny, dtype=np.int8)  # 0 unknown, 1 joins, 2 does not
    cap = 1024
    hf = np.empty(cap)
    hc = np.empty(cap, dtype=np.int64)
    hg = np.empty(cap)
    hs = np.empty(cap, dtype=np.int64)
    size = 0
    count = 0
    leaked = False
    gi = (goal // 4) % nx
    gj = (goal // 4) // nx
    best_g[goal] = 0.0
    hf[0] = py_hypot(ox + gi * res - sx, oy + gj * res - sy)
    hc[0] = count
    hg[0] = 0.0
    hs[0] = goal
    size = 1
    best_total = math.inf
    best_state = -1
    expansions = effort
    pred_s = np.empty(3, dtype=np.int64)
    pred_c = np.empty(3)
    while size:
        # Pop the heap's top (the smallest (f, count)).
        f, gc, st = hf[0], hg[0], hs[0]
        size -= 1
        if size:
            hf[0], hc[0], hg[0], hs[0] = hf[size], hc[size], hg[size], hs[size]
            k = 0
            while True:
                left = 2 * k + 1
                if left >= size:
                    break
                small = left
                if left + 1 < size and _heap_less(hf, hc, left + 1, left):
                    small = left + 1
                if not _heap_less(hf, hc, small, k):
                    break
                _heap_swap(hf, hc, hg, hs, k, small)
                k = small
        if best_state >= 0 and f >= best_total:
            break
        if gc > best_g[st]:
            continue
        expansions += 1
        if expansions > max_expansions:
            return np.empty(0, dtype=np.int64), expansions, True
        hd = st % 4
        cell = st // 4
        i, j = cell % nx, cell // nx
        px, py = ox + i * res, oy + j * res
        dist = py_hypot(px - sx, py - sy)
        if dist <= reach:
            if joins[cell] == 0:
                ok = segment_free(sx, sy, px, py, cells, robots, 0.3, p)
                joins[cell] = 1 if ok else 2
            if joins[cell] == 1:
                if dist < 1e-6:
                    total = gc + tc * quarter_turns(sphi, axis[hd])
                else:
                    ang = math.atan2(py - sy, px - sx)
                    aligned = abs(_nb_wrap(ang - axis[hd])) < 0.05
                    if aligned or turn[j, i]:
                        total = (
                            gc
                            + dist
                            + tc * (quarter_turns(sphi, ang) + quarter_turns(ang, axis[hd]))
                        )
                    else:
                        total = math.inf
                if best_state < 0 or total < best_total:
                    best_total, best_state = total, st
        # Predecessors: a forward move from the node behind, or a turn here.
        pi_, pj = i - _STEP_I[hd], j - _STEP_J[hd]
        m = 0
        if 0 <= pi_ < nx and 0 <= pj < ny:
            if free[pj, pi_]:
                pred_s[m] = (pj * nx + pi_) * 4 + hd
                pred_c[m] = res
                m += 1
        elif not leaked and wall_free(ox, oy, pi_, pj, p):
            leaked = True
        if turn[j, i]:
            pred_s[m] = cell * 4 + (hd + 1) % 4
            pred_c[m] = tc
            pred_s[m + 1] = cell * 4 + (hd + 3) % 4
            pred_c[m + 1] = tc
            m += 2
        for q in range(m):
            pst = pred_s[q]
            ng = gc + pred_c[q]
            if ng < best_g[pst]:
                best_g[pst] = ng
                nxt[pst] = st
                count += 1
                pc = pst // 4
                hval = ng + py_hypot(ox + (pc % nx) * res - sx, oy + (pc // nx) * res - sy)
                if size == cap:
                    cap *= 2
                    hf2 = np.empty(cap)
                    hc2 = np.empty(cap, dtype=np.int64)
                    hg2 = np.empty(cap)
                    hs2 = np.empty(cap, dtype=np.int64)
                    hf2[:size] = hf
                    hc2[:size] = hc
                    hg2[:size] = hg
                    hs2[:size] = hs
                    hf, hc, hg, hs = hf2, hc2, hg2, hs2
                k = size
                hf[k], hc[k], hg[k], hs[k] = hval, count, ng, pst
                size += 1
                while k > 0:
                    parent = (k - 1) // 2
                    if not _heap_less(hf, hc, k, parent):
                        break
                    _heap_swap(hf, hc, hg, hs, k, parent)
                    k = parent
    if best_state < 0:
        return np.empty(0, dtype=np.int64), expansions, leaked
    n = 1
    st = best_state
    while nxt[st] >= 0:
        st = nxt[st]
        n += 1
    seq = np.empty(n, dtype=np.int64)
    st = best_state
    for k in range(n):
        seq[k] = st
        st = nxt[st]
    return seq, expansions, leaked


@_jit
def _smooth(
    ox: float, oy: float, nx: int, turn: np.ndarray, sx: float, sy: float, seq: np.ndarray,
    cells: np.ndarray, robots: np.ndarray, p: np.ndarray,
) -> tuple[np.ndarray, float, float]:  # fmt: skip
    """``LatticePlanner._smooth``: (the path's vertices, the pre-dock point)."""
    res = p[F_RES]
    nodes = np.empty(len(seq), dtype=np.int64)  # node index j * nx + i
    m = 0
    for st in seq:
        node = st // 4
        if m == 0 or nodes[m - 1] != node:
            nodes[m] = node
            m += 1
    px = np.empty(m)
    py = np.empty(m)
    tn = np.empty(m, dtype=np.bool_)
    for k in range(m):
        i, j = nodes[k] % nx, nodes[k] // nx
        px[k] = ox + i * res
        py[k] = oy + j * res
        tn[k] = turn[j, i]
    goal_h = seq[-1] % 4
    run = len(seq) - 1
    while run > 0 and seq[run - 1] % 4 == goal_h and seq[run - 1] // 4 != seq[run] // 4:
        run -= 1
    first = 0
    while nodes[first] != seq[run] // 4:
        first += 1
    pre = first
    for k in range(m - 1, first - 1, -1):
        if tn[k]:
            pre = k
            break
    out = np.empty((m + 2, 2))
    out[0, 0], out[0, 1] = sx, sy
    n_out = 1
    cx, cy, cur_k = sx, sy, -1
    has_arrival = False
    ax = ay = 0.0
    while cur_k < pre:
        chosen = cur_k + 1
        for k in range(pre, cur_k + 1, -1):
            if k != pre and not tn[k]:
                continue
            d0, d1 = px[k] - cx, py[k] - cy
            if has_arrival and abs(d0 * ay - d1 * ax) > 1e-9:
                continue
            if segment_free(cx, cy, px[k], py[k], cells, robots, 0.3 if cur_k < 0 else 0.0, p):
                chosen = k
                break
        d0, d1 = px[chosen] - cx, py[chosen] - cy
        if tn[chosen]:
            has_arrival = False
        else:
            norm = max(math.hypot(d0, d1), 1e-12)
            has_arrival, ax, ay = True, d0 / norm, d1 / norm
        out[n_out, 0], out[n_out, 1] = px[chosen], py[chosen]
        n_out += 1
        cx, cy, cur_k = px[chosen], py[chosen], chosen
    if pre != m - 1:
        out[n_out, 0], out[n_out, 1] = px[m - 1], py[m - 1]
        n_out += 1
    # Drop vertices that repeat (the start on a node).
    keep = 1
    for k in range(1, n_out):
        if math.hypot(out[k, 0] - out[k - 1, 0], out[k, 1] - out[k - 1, 1]) > 1e-9:
            out[keep, 0], out[keep, 1] = out[k, 0], out[k, 1]
            keep += 1
    return out[:keep].copy(), px[pre], py[pre]


@_jit
def _windows(
    sx: float, sy: float, gx: float, gy: float, cells: np.ndarray, p: np.ndarray
) -> np.ndarray:
    """``LatticePlanner._windows``: (w, 4) boxes (x0, y0, x1, y1), consecutive repeats dropped."""
    margin, width, height = p[F_MARGIN], p[F_WIDTH], p[F_HEIGHT]
    lo0, lo1 = min(sx, gx), min(sy, gy)
    hi0, hi1 = max(sx, gx), max(sy, gy)
    raw = np.empty((3, 4))
    raw[0, 0], raw[0, 1] = lo0 - margin, lo1 - margin
    raw[0, 2], raw[0, 3] = hi0 + margin, hi1 + margin
    nb = 1
    if cells.shape[0]:
        mx0, my0 = cells[0, 0], cells[0, 1]
        mx1, my1 = mx0, my0
        for c in range(1, cells.shape[0]):
            mx0, mx1 = min(mx0, cells[c, 0]), max(mx1, cells[c, 0])
            my0, my1 = min(my0, cells[c, 1]), max(my1, cells[c, 1])
        raw[1, 0] = min(lo0, mx0 - 1.0) - margin
        raw[1, 1] = min(lo1, my0 - 1.0) - margin
        raw[1, 2] = max(hi0, mx1 + 1.0) + margin
        raw[1, 3] = max(hi1, my1 + 1.0) + margin
        nb = 2
    raw[nb, 0], raw[nb, 1], raw[nb, 2], raw[nb, 3] = 0.0, 0.0, width, height
    nb += 1
    out = np.empty((3, 4))
    n = 0
    for b in range(nb):
        b0, b1 = max(raw[b, 0], 0.0), max(raw[b, 1], 0.0)
        b2, b3 = min(raw[b, 2], width), min(raw[b, 3], height)
        if n == 0 or not (
            b0 == out[n - 1, 0] and b1 == out[n - 1, 1]
            and b2 == out[n - 1, 2] and b3 == out[n - 1, 3]
        ):  # fmt: skip
            out[n, 0], out[n, 1], out[n, 2], out[n, 3] = b0, b1, b2, b3
            n += 1
    return out[:n]


@_jit
def plan_query(
    sx: float, sy: float, sphi: float, gx: float, gy: float, hg: int,
    cells: np.ndarray, robots: np.ndarray, p: np.ndarray, axis: np.ndarray,
    block_free: np.ndarray, block_turn: np.ndarray,
    max_expansions: int, enclosed_states: int, early_exit: bool,
) -> tuple[int, np.ndarray, float, float, int, bool]:  # fmt: skip
    """One query (``LatticePlanner.solve`` without static polygons): (outcome code, path
    (empty: none), pre-dock x and y (NaN: none), expansions, leaked)."""
    nan = math.nan
    no_path = np.empty((0, 2))
    fx, fy = sx, sy
    moved = False
    if not turn_free(sx, sy, cells, robots, p):
        # Too close to something to turn: first drive straight, forwards or backwards.
        moved, fx, fy = straight_out(sx, sy, sphi, cells, robots, p)
    res = p[F_RES]
    status = UNREACHABLE
    effort = 0
    leaked = False
    windows = _windows(fx, fy, gx, gy, cells, p)
    for w in range(windows.shape[0]):
        x0, y0, x1, y1 = windows[w, 0], windows[w, 1], windows[w, 2], windows[w, 3]
        # Nodes are aligned with the goal (and so with the organism's lattice).
        i_lo = math.ceil((x0 - gx) / res - 1e-9)
        j_lo = math.ceil((y0 - gy) / res - 1e-9)
        ox = gx + i_lo * res
        oy = gy + j_lo * res
        nx = max(math.floor((x1 - ox) / res + 1e-9) + 1, 1)
        ny = max(math.floor((y1 - oy) / res + 1e-9) + 1, 1)
        free, turn, ok = grid_masks(ox, oy, nx, ny, cells, robots, p, block_free, block_turn)
        if not ok:
            return OFF_LATTICE, no_path, nan, nan, effort, leaked
        gi = int(np.rint((gx - ox) / res))
        gj = int(np.rint((gy - oy) / res))
        if not (0 <= gi < nx and 0 <= gj < ny) or not free[gj, gi]:
            return GOAL_BLOCKED, no_path, nan, nan, effort, leaked
        goal = (gj * nx + gi) * 4 + hg
        if (
            w > 0
            and early_exit
            and _start_enclosed(
                ox, oy, nx, ny, free, turn, fx, fy, goal, cells, robots, p, axis, enclosed_states
            )
        ):
            return UNREACHABLE, no_path, nan, nan, effort, leaked
        seq, effort, leaked = _search(ox, oy, nx, ny, free, turn, fx, fy, sphi, goal, cells,
                                      robots, p, axis, effort, max_expansions)  # fmt: skip
        if len(seq) == 0:
            status = TIMEOUT if effort >= max_expansions else UNREACHABLE
            if status == TIMEOUT or (early_exit and not leaked):
                # A search that never reached past the window's edge explored everything
                # the goal is reachable from: a bigger window adds nothing.
                break
            continue
        path, prx, pry = _smooth(ox, oy, nx, turn, fx, fy, seq, cells, robots, p)
        if moved:
            full = np.empty((len(path) + 1, 2))
            full[0, 0], full[0, 1] = sx, sy
            full[1:] = path
            path = full
        return EXACT, path, prx, pry, effort, leaked
    return status, no_path, nan, nan, effort, leaked


def warm(planner_kernel: tuple) -> None:
    """Load ``plan_query`` now (numba's start-up in a run's setup, not in its first query),
    for the argument types the planner passes: ``planner_kernel`` is what
    ``LatticePlanner._load_kernel`` returns."""
    plan_query_, params, axis, block_free, block_turn = planner_kernel
    none = np.zeros((0, 2))
    plan_query_(1.0, 1.0, 0.0, 2.0, 1.0, 0, none, none, params, axis, block_free, block_turn,
                10, 10, True)  # fmt: skip


__all__ = ["N_FLOATS", "plan_query", "py_hypot", "warm"]
