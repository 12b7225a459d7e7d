"""Vectorised sensor models over robot poses: proximity, the recruiting beacon, walls, obstacles.

Pure numpy functions of poses (x, y, phi) so that a controller can be handed exactly what its
own sensors would see. The DAM harness builds every robot's sensor frame
(``shapec.formers.dam.sensors``) with ``frame_readings``: the proximity, wall and bump
readings of these functions in one compiled pass (``shapec.sim.kernels``), the same floats.
Bearings are in the robot's frame: 0 straight ahead, positive to the left (counter-clockwise),
in [-pi, pi).
"""

from __future__ import annotations

import itertools
import math
import threading
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from shapec.lattice import inside_polygon, nearest_on_segments, wrap_array
from shapec.sim import kernels
from shapec.sim.overlap import worker

#: Pairwise distances are cheaper than a k-d tree below this many robots.
PAIRWISE_MAX = 200


def bearing_to(poses: np.ndarray, points: np.ndarray) -> np.ndarray:
    """Bearing of points in each robot's frame; poses (..., 3), points broadcastable (..., 2)."""
    poses = np.asarray(poses, dtype=float)
    points = np.asarray(points, dtype=float)
    dx = points[..., 0] - poses[..., 0]
    dy = points[..., 1] - poses[..., 1]
    return wrap_array(np.arctan2(dy, dx) - poses[..., 2])


def proximity(
    poses: np.ndarray, radius: float, docked: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Every robot's two proximity readings: the nearest free robot within ``radius`` (centre
    to centre; inf and bearing 0 if none, and for a docked module, which reacts to no robot)
    and the nearest organism module's surface (its centre distance less half a size: the
    organism is sensed like a wall; inf if there is none).

    Returns (free distance, free bearing, organism distance, organism bearing), each (N,). Up
    to ``PAIRWISE_MAX`` robots one N x N distance matrix serves both; above, a k-d tree finds
    the nearest free robot and the N x M comparison the nearest module (the reference of the
    compiled frame, ``frame_readings``, which runs use)."""
    if len(poses) <= PAIRWISE_MAX:
        return pairwise(poses, radius, docked)
    near_d, near_b = nearest(poses, radius, ~docked)
    org_d, org_b = organism_distance(poses, docked)
    return near_d, near_b, org_d, org_b


def nearest(poses: np.ndarray, radius: float, cols: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Distance and bearing from every robot among ``cols`` (a boolean mask) to the nearest
    other robot among them within ``radius``; inf and 0 where none is in range and for the
    robots outside ``cols``. Above ``PAIRWISE_MAX`` robots a k-d tree lists the pairs in range
    (robots are sparse at this range: a few pairs, where a nearest-neighbour query per robot
    cost three times as much) and the nearest of each robot's pairs is taken."""
    n = len(poses)
    idx = np.flatnonzero(cols)
    out_d, out_b = np.full(n, np.inf), np.zeros(n)
    if len(idx) < 2:
        return out_d, out_b
    xy = poses[idx, :2]
    if n > PAIRWISE_MAX:
        a, b, d = _nearest_pairs(xy, radius)
    else:
        dx = xy[None, :, 0] - xy[:, None, 0]
        dy = xy[None, :, 1] - xy[:, None, 1]
        d2 = dx * dx + dy * dy
        np.fill_diagonal(d2, np.inf)
        b = np.argmin(d2, axis=1)
        a = np.arange(len(idx))
        d = np.sqrt(d2[a, b])
        near = d <= radius
        a, b, d = a[near], b[near], d[near]
    ang = np.arctan2(xy[b, 1] - xy[a, 1], xy[b, 0] - xy[a, 0]) - poses[idx[a], 2]
    out_d[idx[a]], out_b[idx[a]] = d, wrap_array(ang)
    return out_d, out_b


def _nearest_pairs(xy: np.ndarray, radius: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(a, b, d): each point a with another point within ``radius``, its nearest such point b
    (ties to the smaller index) and their distance (a compiled cell-list kernel, ``kernels``)."""
    return kernels.nearest_within(xy, radius)


def _nearest_pairs_tree(
    xy: np.ndarray, radius: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``_nearest_pairs`` through a k-d tree's pairs in range (the reference the kernel is
    tested against)."""
    from scipy.spatial import cKDTree

    pairs = cKDTree(xy).query_pairs(radius * (1.0 + 1e-9) + 1e-9, output_type="ndarray")
    a = np.concatenate([pairs[:, 0], pairs[:, 1]])
    b = np.concatenate([pairs[:, 1], pairs[:, 0]])
    dx = xy[b, 0] - xy[a, 0]
    dy = xy[b, 1] - xy[a, 1]
    d = np.sqrt(dx * dx + dy * dy)
    keep = d <= radius
    a, b, d = a[keep], b[keep], d[keep]
    order = np.lexsort((b, d, a))
    a, b, d = a[order], b[order], d[order]
    first = np.ones(len(a), dtype=bool)
    first[1:] = a[1:] != a[:-1]
    return a[first], b[first], d[first]


def pairwise(
    poses: np.ndarray, radius: float, docked: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """``proximity`` from one N x N distance matrix (small swarms). Written for few numpy
    calls (at 30 robots each call costs more than its arithmetic): the free robots' and the
    modules' nearest come from the same matrix with the other kind's columns at infinity
    (adding 0 leaves a distance as it is; the columns' penalties are kept while the modules
    stay the same), and the picked entries are gathered by flat index."""
    n = len(poses)
    flat, flat2 = _rows(n)
    x, y = poses[:, 0], poses[:, 1]
    dx = x - x[:, None]  # [i, j]: from robot i to robot j
    dy = y - y[:, None]
    d2 = dx * dx
    d2 += dy * dy
    d2.flat[:: n + 1] = np.inf
    if np.count_nonzero(docked):
        free_cols, module_cols = _penalties(docked)
        free = d2 + free_cols
        org = d2 + module_cols
        k = org.argmin(axis=1)
        od = np.sqrt(org.take(flat + k)) - 0.5
    else:
        free, k, od = d2, np.zeros(n, dtype=np.intp), np.full(n, np.inf)
    j = free.argmin(axis=1)
    pick = flat2 + np.concatenate([j, k])
    phi = poses[:, 2]
    bear = wrap_array(np.arctan2(dy.take(pick), dx.take(pick)) - np.concatenate([phi, phi]))
    d = np.sqrt(free.take(flat + j))
    far = d <= radius
    np.logical_not(far, out=far)
    far |= docked  # a module takes no free-robot reading
    return (
        np.where(far, np.inf, d),
        np.where(far, 0.0, bear[:n]),
        od,
        np.where(od < np.inf, bear[n:], 0.0),
    )


_ROWS: dict[int, tuple[np.ndarray, np.ndarray]] = {}


def _rows(n: int) -> tuple[np.ndarray, np.ndarray]:
    """The flat index of each row's first entry in an n x n matrix, and that twice (for
    ``pairwise``), made once per swarm size."""
    got = _ROWS.get(n)
    if got is None:
        flat = np.arange(n) * n
        got = _ROWS[n] = (flat, np.concatenate([flat, flat]))
    return got


_PENALTIES: dict[bytes, tuple[np.ndarray, np.ndarray]] = {}


def _penalties(docked: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(N,) column penalties of ``pairwise``: infinity on the modules' columns (for the free
    robots' nearest) and on the free robots' columns (for the modules'); the last modules'."""
    key = docked.tobytes()
    got = _PENALTIES.get(key)
    if got is None:
        _PENALTIES.clear()
        got = _PENALTIES[key] = (np.where(docked, np.inf, 0.0), np.where(docked, 0.0, np.inf))
    return got


def organism_distance(poses: np.ndarray, docked: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Distance from each robot centre to the nearest organism module's surface (its centre
    distance less half a size) and its bearing; inf and 0 without an organism."""
    idx = np.flatnonzero(docked)
    n = len(poses)
    if len(idx) == 0:
        return np.full(n, np.inf), np.zeros(n)
    return _nearest_module(poses, np.arange(n), idx)


def _nearest_module(
    poses: np.ndarray, rows: np.ndarray, idx: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """``organism_distance`` of the robots ``rows`` against every module ``idx`` (ascending):
    exact distances, ties to the smallest robot id (argmin's first)."""
    dx = poses[None, idx, 0] - poses[rows, None, 0]
    dy = poses[None, idx, 1] - poses[rows, None, 1]
    d = np.hypot(dx, dy)
    d[idx == rows[:, None]] = np.inf
    k = np.argmin(d, axis=1)
    r = np.arange(len(rows))
    b = wrap_array(np.arctan2(dy[r, k], dx[r, k]) - poses[rows, 2])
    return d[r, k] - 0.5, b


class Neighbourhood:
    """One tick's indexes over every robot centre, each built when first asked for: a k-d
    tree for the swarm channel in a small swarm and for its relay check (which ask it for the
    robots within a radius: the tree's shape does not change the answer, so it is built the
    quick way) and, above
    ``PAIRWISE_MAX`` robots, the range sensor's cell list (``grid``)."""

    def __init__(self, xy: np.ndarray) -> None:
        self.xy = xy
        self._tree: object | None = None
        self._grid: tuple[Any, ...] | None = None

    @property
    def tree(self) -> Any:
        if self._tree is None:
            from scipy.spatial import cKDTree

            self._tree = cKDTree(self.xy, balanced_tree=False, compact_nodes=False)
        return self._tree

    @property
    def grid(self) -> tuple[Any, ...]:
        """The robot centres in square cells of ``_SCAN_CELL`` (``kernels.within``'s)."""
        if self._grid is None:
            x = np.ascontiguousarray(self.xy[:, 0], dtype=np.float64)
            y = np.ascontiguousarray(self.xy[:, 1], dtype=np.float64)
            # At most about 4 cells a robot, however sparse the swarm.
            extent = max(float(np.ptp(x)), float(np.ptp(y)))
            cell = max(_SCAN_CELL, extent / (2.0 * math.sqrt(len(x))))
            x0, y0, nx, ny, start, order = kernels.module_grid(np.column_stack([x, y]), cell)
            self._grid = (x0, y0, nx, ny, start, order, cell, x, y)
        return self._grid


#: The side of the range sensor's cells [sizes].
_SCAN_CELL = 2.5


class RangeSensor:
    """Every robot's range sensor in one tick: ``scan(i, r)`` is the (k, 2) centres of the
    other robots within r of robot i, in robot id order; ``modules(i, r)`` those of them that
    are docked modules (``docked``: a module answers with its own IR, so the sensor tells it
    from a free robot). Up to ``PAIRWISE_MAX`` robots each scan measures every robot; above, a
    cell list built at the first scan of the tick (``Neighbourhood.grid``) proposes the
    robots in range and the same exact distances decide (compiled, ``kernels.within``)."""

    def __init__(
        self, xy: np.ndarray, near: Neighbourhood | None = None, docked: np.ndarray | None = None
    ) -> None:
        self.xy = xy
        self.near = near if near is not None else Neighbourhood(xy)
        self.docked = docked
        # A recruit scans for robots and for modules at the same radius in one tick: the
        # robots in range are found once (read only: callers get fresh arrays).
        self._hits: dict[tuple[int, float], np.ndarray] = {}

    def _within(self, i: int, radius: float) -> np.ndarray:
        """Ids of the other robots within ``radius`` of robot i, ascending."""
        key = (i, radius)
        hit = self._hits.get(key)
        if hit is None:
            hit = self._hits[key] = self._find(i, radius)
        return hit

    def _find(self, i: int, radius: float) -> np.ndarray:
        xy = self.xy
        if len(xy) <= PAIRWISE_MAX:
            d = np.hypot(xy[:, 0] - xy[i, 0], xy[:, 1] - xy[i, 1])
            d[i] = np.inf
            return np.flatnonzero(d <= radius)
        return kernels.within(self.near.grid, i, radius)

    def scan(self, i: int, radius: float) -> np.ndarray:
        return self.xy[self._within(i, radius)]

    def modules(self, i: int, radius: float) -> np.ndarray:
        """The centres of the docked modules within ``radius`` of robot i (none without
        ``docked``)."""
        if self.docked is None:
            return np.zeros((0, 2))
        ids = self._within(i, radius)
        return self.xy[ids[self.docked[ids]]]


def in_beacon_sector(
    robot_xy: np.ndarray,
    beacon_xy: np.ndarray,
    beacon_normal_angle: float,
    range_: float,
    half_angle: float,
) -> np.ndarray:
    """Which robots (rows of robot_xy, (k, 2) or (2,)) receive a beacon at beacon_xy that
    emits within half_angle of the direction beacon_normal_angle, up to range_ away.

    With +-90 degrees this is the thesis' half disc in front of the docking side (Fig. 3.10);
    the beacon sits at the docking face's centre."""
    robot_xy = np.asarray(robot_xy, dtype=float)
    d = robot_xy - np.asarray(beacon_xy, dtype=float)
    dist = np.hypot(d[..., 0], d[..., 1])
    along = d[..., 0] * math.cos(beacon_normal_angle) + d[..., 1] * math.sin(beacon_normal_angle)
    # Angle test without arctan: cos(angle to the normal) >= cos(half_angle).
    within = along >= dist * math.cos(half_angle) - 1e-12
    return (dist <= range_) & within


def wall_distance(poses: np.ndarray, width: float, height: float) -> tuple[np.ndarray, np.ndarray]:
    """Distance from each robot's centre to the nearest arena wall and that wall's bearing
    (the direction of the closest wall point) in the robot's frame; each (N,)."""
    poses = np.asarray(poses, dtype=float)
    x, y = poses[:, 0], poses[:, 1]
    east, north = width - x, height - y
    gx, gy = np.minimum(x, east), np.minimum(y, north)
    use_x = gx <= gy
    towards = np.where(
        use_x,
        np.where(east <= x, 0.0, math.pi),
        np.where(north <= y, math.pi / 2, -math.pi / 2),
    )
    return np.where(use_x, gx, gy), wrap_array(towards - poses[:, 2])


def polygons_within(
    poses: np.ndarray, edges: tuple[np.ndarray, np.ndarray, np.ndarray], radius: float
) -> np.ndarray:
    """(N, P) bool: which of P polygons come within ``radius`` of each robot's centre (their
    outline, or the centre inside). ``edges``: every polygon's edges a -> b, concatenated, and
    the index of each polygon's first edge (``polygon_edge_table``)."""
    poses = np.asarray(poses, dtype=float)
    a, b, first = edges
    d = nearest_on_segments(poses[:, 0], poses[:, 1], a, b)[0]
    near = np.minimum.reduceat(d, first, axis=1) <= radius
    if near.all():
        return near
    ends = np.append(first[1:], len(a))
    for k, (lo, hi) in enumerate(zip(first.tolist(), ends.tolist(), strict=True)):
        if not near[:, k].all():  # a centre inside a polygon reaches it too
            near[:, k] |= inside_polygon(poses[:, 0], poses[:, 1], a[lo:hi])
    return near


def polygon_edge_table(
    polygons: Sequence[np.ndarray],
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Every polygon's edges a -> b concatenated, and the index of each polygon's first edge."""
    polys = [np.asarray(p, dtype=float) for p in polygons]
    a = np.concatenate(polys)
    b = np.concatenate([np.roll(p, -1, axis=0) for p in polys])
    first = np.cumsum([0] + [len(p) for p in polys[:-1]])
    return a, b, first


def obstacle_distance(
    poses: np.ndarray, polygons: Sequence[np.ndarray]
) -> tuple[np.ndarray, np.ndarray]:
    """Distance from each robot's centre to the nearest obstacle outline and its bearing in
    the robot's frame; inf and 0 where there are no obstacles. Centres inside a polygon get
    distance 0."""
    poses = np.asarray(poses, dtype=float)
    n = len(poses)
    if not polygons:
        return np.full(n, np.inf), np.zeros(n)
    a = np.concatenate([np.asarray(p, dtype=float) for p in polygons])
    b = np.concatenate([np.roll(np.asarray(p, dtype=float), -1, axis=0) for p in polygons])
    d, cx, cy = nearest_on_segments(poses[:, 0], poses[:, 1], a, b)
    k = np.argmin(d, axis=1)
    rows = np.arange(n)
    dist = d[rows, k]
    inside = np.zeros(n, dtype=bool)
    for poly in polygons:
        inside |= inside_polygon(poses[:, 0], poses[:, 1], np.asarray(poly, dtype=float))
    closest = np.stack([cx[rows, k], cy[rows, k]], axis=1)
    return np.where(inside, 0.0, dist), bearing_to(poses, closest)


#: Up to this many modules the ring search measures every module from every robot.
_BRUTE_MODULES = 8
#: The side of the module grid's cells [sizes] (modules sit a size apart: a few a cell).
_MODULE_CELL = 2.0
#: The candidate table's cells: at most about this many over the arena (then larger than 1).
_TABLE_CELLS = 40_000
#: The most candidates a table cell keeps (a cell with more asks the ring search).
_TABLE_CAP = 32


class ModuleGrid:
    """The docked modules for the frame kernel (``frame_readings``): a grid of them (the
    ring search's), a table over the arena of each cell's candidates (every module that
    can be the nearest of some point in the cell: a free robot measures only those) and
    each module's own nearest other module. Docked robots are static: all of it is kept
    until a module joins, leaves or moves; a join only adds to the table, anything else
    builds it again."""

    def __init__(self) -> None:
        self._key: bytes | None = None
        self._arrays: tuple[Any, ...] = ()
        self._idx = np.zeros(0, dtype=np.intp)
        self._fixed = b""
        self._table: tuple[Any, ...] = ()
        self._shape: tuple[int, float, float] = (0, 0.0, 0.0)

    def arrays(
        self, poses: np.ndarray, idx: np.ndarray, arena: tuple[float, float]
    ) -> tuple[Any, ...]:
        """The kernel's module arguments for the modules ``idx`` (ascending) at ``poses``."""
        fixed = poses[idx, :2]
        key = idx.tobytes() + fixed.tobytes()
        if key != self._key:
            brute = len(idx) <= _BRUTE_MODULES
            grid = kernels.module_grid(fixed if not brute else fixed[:0], _MODULE_CELL)
            ids = np.ascontiguousarray(idx, dtype=np.intp)
            t = self._update(poses, ids, fixed, arena)
            # Up to _BRUTE_MODULES modules every free robot measures them all (a few
            # entries, where its table cell would be a read from memory): no table.
            cand = (t[0], t[1], t[2], 0 if brute else t[3], t[4], t[6], t[7], t[8])
            self._arrays = (ids, brute, grid[0], grid[1], _MODULE_CELL, *grid[2:], cand,
                            t[9], t[10])  # fmt: skip
            self._key = key
        return self._arrays

    def _update(
        self, poses: np.ndarray, idx: np.ndarray, fixed: np.ndarray, arena: tuple[float, float]
    ) -> tuple[Any, ...]:
        """The table with the modules ``idx``: the last one with the new modules added if
        no module left or moved (and the swarm and arena are the same), else a new one."""
        old, shape = self._idx, (len(poses), float(arena[0]), float(arena[1]))
        at = np.searchsorted(idx, old)
        kept = (
            shape == self._shape
            and bool(self._table)
            and bool(np.all(at < len(idx)))
            and bool(np.array_equal(idx[np.minimum(at, len(idx) - 1)], old))
            and fixed[at].tobytes() == self._fixed
        )
        if not kept:
            self._table, self._shape, old = _new_table(*shape), shape, idx[:0]
        adds = np.setdiff1d(idx, old, assume_unique=True).astype(np.intp)
        if len(adds):
            kernels.modules_add(poses, old, adds, self._table)
        self._idx, self._fixed = idx, fixed.tobytes()
        return self._table


def _new_table(n: int, width: float, height: float) -> tuple[Any, ...]:
    """An empty candidate table over the arena (a cell's margin around it) for n robots:
    (x0, y0, cell, nx, ny, bound, count, lists, over, dock_d, dock_k)."""
    cell = max(1.0, math.sqrt((width + 2.0) * (height + 2.0) / _TABLE_CELLS))
    nx = math.ceil((width + 2.0) / cell)
    ny = math.ceil((height + 2.0) / cell)
    return (-1.0, -1.0, cell, nx, ny, np.full(nx * ny, np.inf),
            np.zeros(nx * ny, dtype=np.intp), np.empty((nx * ny, _TABLE_CAP), dtype=np.int32),
            np.zeros(nx * ny, dtype=np.bool_), np.full(n, np.inf),
            np.full(n, -1, dtype=np.intp))  # fmt: skip


def load_frame_kernels() -> None:
    """Load ``frame_readings``' and the range sensor's compiled kernels now: numba's import
    and the disk cache, which numba reads at a kernel's first call, so each is called once
    on a made-up frame with the argument types of a run's (about 0.5-1 s of CPU and 100 MB
    once a process: a run of more than ``PAIRWISE_MAX`` robots loads them while it is set
    up; a process of many small runs may, and its small frames then use them too)."""
    if _loaded:
        return
    kernels.load_frame_kernels()
    poses = np.array([[1.0, 1.0, 0.0], [2.0, 1.0, 0.5], [1.0, 3.0, 1.0]])
    docked = np.array([False, False, True])
    normals = np.array([[0.0, 0.0], [1.0, 0.0], [0.0, 0.0]])
    _bearings(poses, kernels.frame_readings_small(poses, docked, 2.5, (5.0, 5.0), normals))
    for count in (1, _BRUTE_MODULES + 1):  # the modules' brute force and their grid
        many = np.tile(poses, (count, 1))
        many[:, 0] += np.arange(len(many))
        stacked = np.tile(docked, count)
        _frame_large(many, 2.5, stacked, (50.0, 5.0), np.tile(normals, (count, 1)),
                     ModuleGrid())  # fmt: skip
    kernels.within(Neighbourhood(poses[:, :2]).grid, 0, 2.0)
    _loaded.append(True)


_loaded: list[bool] = []


def frame_readings(
    poses: np.ndarray,
    radius: float,
    docked: np.ndarray,
    arena: tuple[float, float],
    normals: np.ndarray,
    modules: ModuleGrid,
) -> tuple[np.ndarray, ...]:
    """A sensor frame's readings in one compiled pass: ``proximity`` (up to
    ``PAIRWISE_MAX`` robots by ``pairwise``'s rule, every pair measured; above, over cell
    lists: the nearest free robot by the cell-list kernel's rule, the nearest module by
    ``organism_distance``'s through ``modules``), ``wall_distance`` and the bump bearing
    ``wrap(arctan2(normal) - phi)``: the same floats as those functions. A small swarm
    uses the kernels only once they are loaded (``load_frame_kernels``: a large run or a
    process of many runs loads them), else those numpy functions themselves.

    Returns (near_d, near_b, module_d, module_b, wall_d, wall_b, bump_b), each (N,)."""
    if len(poses) > PAIRWISE_MAX:
        return _frame_large(poses, radius, docked, arena, normals, modules)
    if not _loaded:  # numba's import and first load cost more than a small run saves
        return frame_numpy(poses, radius, docked, arena, normals)
    poses = np.ascontiguousarray(poses, dtype=np.float64)
    normals = np.ascontiguousarray(normals, dtype=np.float64)
    picks = kernels.frame_readings_small(poses, docked, radius, arena, normals)
    return _bearings(poses, picks)


#: Robots a chunk of a large frame holds, about (the chunks follow from the swarm's size
#: alone: the same chunks, so the same floats, on one thread or two).
_CHUNK = 2500
#: Whether a large frame hands chunks to the world's worker thread (``shapec.sim.overlap``).
FRAME_THREADS = True


def frame_chunks(n: int) -> np.ndarray:
    """The chunks' bounds of a large frame of n robots: chunk k is rows b[k]..b[k+1]-1."""
    count = max(2, round(n / _CHUNK))
    return np.arange(count + 1, dtype=np.intp) * n // count


def _frame_large(
    poses: np.ndarray,
    radius: float,
    docked: np.ndarray,
    arena: tuple[float, float],
    normals: np.ndarray,
    modules: ModuleGrid,
    threads: bool | None = None,
) -> tuple[np.ndarray, ...]:
    """``frame_readings`` over cell lists (whatever the swarm's size), chunk by chunk: each
    chunk's picks, its offsets' arctan2 and its bearings, rows no other chunk writes; with
    ``threads`` (default ``FRAME_THREADS``) the world's worker thread takes chunks too."""
    poses = np.ascontiguousarray(poses, dtype=np.float64)
    normals = np.ascontiguousarray(normals, dtype=np.float64)
    n = len(poses)
    free = np.flatnonzero(~docked)
    mods = modules.arrays(poses, np.flatnonzero(docked), arena)
    bounds = frame_chunks(n)
    prep = kernels.frame_prep(poses, free, bounds, radius)
    f, i = np.empty(n), np.empty(n, dtype=np.intp)
    out = (f, i, np.empty(n), np.empty(n, dtype=np.intp), np.empty(n), np.empty(n),
           np.empty(n, dtype=np.bool_), np.empty(3 * n), np.empty(3 * n))  # fmt: skip
    ang = np.empty(3 * n)
    bear = (np.empty(n), np.empty(n), np.empty(n), np.empty(n))
    y, x = out[7], out[8]

    def run(k: int) -> None:
        lo, hi = int(bounds[k]), int(bounds[k + 1])
        e = kernels.frame_chunk(k, bounds, poses, radius, prep, free, docked, arena, normals,
                                mods, out)  # fmt: skip
        a = slice(3 * lo, 3 * lo + e)
        # arctan2 stays numpy's (its vector loops need not round as the C library does).
        np.arctan2(y[a], x[a], out=ang[a])
        kernels.chunk_bearings(lo, hi, ang, poses, out, bear)

    _run_chunks(run, len(bounds) - 1, FRAME_THREADS if threads is None else threads)
    near_b, module_b, bump_b, wall_b = bear
    return out[0], near_b, out[2], module_b, out[4], wall_b, bump_b


def _run_chunks(run: Callable[[int], None], count: int, threads: bool) -> None:
    """``run(k)`` for every chunk k; with ``threads`` the world's worker thread claims
    chunks as well (whichever thread is free takes the next; a worker still busy with the
    world's job finds none left): each chunk writes only its own rows, so who runs it does
    not change the result. Returns once every chunk is done."""
    if not threads:
        for k in range(count):
            run(k)
        return
    claims = itertools.count()  # next() is atomic: each chunk is claimed once
    done = [threading.Lock() for _ in range(count)]
    for lock in done:
        lock.acquire()
    errors: list[BaseException] = []

    def serve() -> None:
        for k in claims:
            if k >= count:
                return
            try:
                run(k)
            except BaseException as error:  # raised in the calling thread below
                errors.append(error)
            finally:
                done[k].release()

    worker().start(serve)
    serve()
    for lock in done:  # the chunks the worker claimed
        lock.acquire()
    if errors:
        raise errors[0]


def _bearings(poses: np.ndarray, picks: tuple[np.ndarray, ...]) -> tuple[np.ndarray, ...]:
    """``frame_readings``' figures from a kernel's picks: the bearings added."""
    near_d, near_j, module_d, module_k, wall_d, towards, bumped, y, x = picks
    # arctan2 stays numpy's (its vector loops need not round as the C library does).
    near_b, module_b, bump_b, wall_b = kernels.frame_bearings(
        np.arctan2(y, x), towards, poses, near_j, module_k, bumped
    )
    return near_d, near_b, module_d, module_b, wall_d, wall_b, bump_b


def frame_numpy(
    poses: np.ndarray,
    radius: float,
    docked: np.ndarray,
    arena: tuple[float, float],
    normals: np.ndarray,
) -> tuple[np.ndarray, ...]:
    """``frame_readings`` of a small swarm in numpy: ``pairwise``, ``wall_distance`` and the
    bump bearing, the same floats, in about half their numpy calls (at 30 robots a call costs
    more than its arithmetic). The free robots' and the modules' nearest come from one
    (2, N, N) sum of the distance matrix and the column penalties, one ``argmin`` and one
    ``take``; the four bearings (near, module, bump, wall) from one ``arctan2`` over the
    three offsets and one wrap of all four: each element's operations are those of the
    separate functions, in their order (elementwise, so where an element sits in the array
    does not change it)."""
    n = len(poses)
    b = _buffers(n)
    x, y, phi = poses[:, 0], poses[:, 1], poses[:, 2]
    dx, dy, d2 = b.dx, b.dy, b.d2
    np.subtract(x, x[:, None], out=dx)  # [i, j]: from robot i to robot j
    np.subtract(y, y[:, None], out=dy)
    np.multiply(dx, dx, out=d2)
    d2 += np.multiply(dy, dy, out=b.sq)
    b.diagonal[...] = np.inf
    pen = _penalties2(docked)
    both = np.add(d2, pen[0], out=b.both)  # [0]: the free robots' nearest, [1]: the modules'
    jk = both.argmin(axis=2).reshape(-1)
    np.add(b.flat2, jk, out=b.pick)
    dist = np.sqrt(both.take(np.add(b.pick, b.plane, out=b.pick2)))  # fresh: returned
    near_d, module_d = dist[:n], dist[n:]
    module_d -= 0.5
    ys, xs = b.ys, b.xs  # the offsets to the nearest robot, the nearest module, the bump
    dy.take(b.pick, out=ys[: 2 * n])
    dx.take(b.pick, out=xs[: 2 * n])
    ys[2 * n :] = normals[:, 1]
    xs[2 * n :] = normals[:, 0]
    ang = np.empty(4 * n)  # fresh: its rows are returned
    np.arctan2(ys, xs, out=ang[: 3 * n])
    # The nearest wall: gx = min(x, width - x), gy likewise; its direction as wall_distance's.
    xy = poses[:, :2]
    far = np.subtract(b.arena(arena), xy, out=b.far)
    g = np.minimum(xy, far, out=b.g)
    gx, gy = g[:, 0], g[:, 1]
    use_x = gx <= gy
    hi = np.less_equal(far, xy, out=b.hi)
    ang[3 * n :] = np.where(
        use_x,
        np.where(hi[:, 0], 0.0, math.pi),
        np.where(hi[:, 1], math.pi / 2, -math.pi / 2),
    )
    wall_d = np.where(use_x, gx, gy)
    bear = ang.reshape(4, n)
    bear -= phi
    bear += math.pi  # wrap_array's (angle + pi) % 2 pi - pi, in place
    np.remainder(bear, 2.0 * math.pi, out=bear)
    bear -= math.pi
    near = near_d <= radius
    near &= pen[1]  # a module takes no free-robot reading
    return (
        np.where(near, near_d, np.inf),
        np.where(near, bear[0], 0.0),
        module_d,
        np.where(module_d < np.inf, bear[1], 0.0),
        wall_d,
        bear[3],
        bear[2],
    )


class _Buffers:
    """``frame_numpy``'s arrays for one swarm size, kept from tick to tick."""

    def __init__(self, n: int) -> None:
        self.dx, self.dy = np.empty((n, n)), np.empty((n, n))
        self.d2, self.sq = np.empty((n, n)), np.empty((n, n))
        self.diagonal = self.d2.reshape(-1)[:: n + 1]
        self.both = np.empty((2, n, n))
        flat = np.arange(n) * n
        self.flat2 = np.concatenate([flat, flat])  # each row's first entry, twice
        self.plane = np.concatenate([np.zeros(n, dtype=np.intp), np.full(n, n * n)])
        self.pick, self.pick2 = np.empty(2 * n, dtype=np.intp), np.empty(2 * n, dtype=np.intp)
        self.ys, self.xs = np.empty(3 * n), np.empty(3 * n)
        self.far, self.g = np.empty((n, 2)), np.empty((n, 2))
        self.hi = np.empty((n, 2), dtype=bool)
        self._arena: tuple[tuple[float, float], np.ndarray] | None = None

    def arena(self, size: tuple[float, float]) -> np.ndarray:
        """(width, height) as an array (made once per arena)."""
        if self._arena is None or self._arena[0] != size:
            self._arena = (size, np.array(size, dtype=float))
        return self._arena[1]


#: Each thread's ``_Buffers`` by swarm size (a Dask worker runs its runs in threads: two runs
#: of one size must not share the arrays they write).
_LOCAL = threading.local()


def _buffers(n: int) -> _Buffers:
    kept: dict[int, _Buffers] | None = getattr(_LOCAL, "buffers", None)
    if kept is None:
        kept = _LOCAL.buffers = {}
    got = kept.get(n)
    if got is None:
        if len(kept) > 8:
            kept.clear()
        got = kept[n] = _Buffers(n)
    return got


_PENALTIES2: dict[bytes, tuple[np.ndarray, np.ndarray]] = {}


def _penalties2(docked: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``frame_numpy``'s (2, 1, N) column penalties (the free robots' nearest: infinity on the
    modules' columns; the modules': on the free robots'), and which robots are free; the last
    modules'."""
    key = docked.tobytes()
    got = _PENALTIES2.get(key)
    if got is None:
        _PENALTIES2.clear()
        pen = np.stack([np.where(docked, np.inf, 0.0), np.where(docked, 0.0, np.inf)])
        got = _PENALTIES2[key] = (pen[:, None, :], ~docked)
    return got
