"""Collision-free approach paths for a recruited robot: OMPL RRTConnect on a clearance grid.

The robot is a disc of radius 0.71 (it covers the unit square at any heading, so a robot that
turns on the spot can follow the path) moving in R2; obstacles are the static polygons and
arena walls, the organism's unit squares and the robots it senses (discs of radius 0.71).

How a query runs:
1. A clearance grid (exact distance from each 0.05-unit cell centre to the nearest obstacle)
   over a window around start, goal and organism: the static part is computed once, the
   organism and robots are stamped per query. The OMPL checker is then one pure-Python lookup.
2. Start and goal often sit close to something (a robot beside the recruit, organism modules
   beside the docking cell: the docking goal is only 0.707 from their corners). The footprint
   therefore narrows near them: r(p) = min(r, c_s + k |p - s|, c_g + k |p - g|), where c_s,
   c_g are the clearances available at start and goal; the path has to widen its clearance as
   it leaves the start and may narrow it only as it closes in on the goal.
3. Unreachable goals (on an obstacle, or inside an enclosed cavity) are filtered by a flood
   fill of the grid before OMPL is asked, so they cost no planning time.
4. RRTConnect with a validity resolution of 0.03 units; the grid lookup is padded by the cell
   half-diagonal and half that resolution, so points between checked states are safe too.
5. ``reduceVertices`` + ``partialShortcutPath`` (cheaper than ``simplifySolution``), the
   states copied out at once, and every path re-checked independently against the exact
   geometry, sampled every 0.01 units along each segment.

Determinism: ``ompl.util.RNG.setSeed`` re-seeds OMPL's seed generator on this build (tried:
two queries each preceded by ``setSeed(5)`` give identical paths even after other planning in
the same process). Each query calls it with a seed hashed from the planner's seed and the
query's inputs, and builds every OMPL object afterwards, so the same seed and inputs give the
same path in any order, any number of times. The search stops after a budget of validity
checks: ``check_budget`` (default 40,000), or fewer if ``time_limit`` x 800,000 (about what
this machine's checker does in that time) is smaller, so the outcome does not depend on the
machine's load; a wall-clock cap of 5 x time_limit + 0.1 s is only a safety net against
stalls.
"""

from __future__ import annotations

import hashlib
import itertools
import math
import time
from collections.abc import Sequence
from enum import Enum

import numpy as np
from ompl import base as ob
from ompl import geometric as og
from ompl import util as ou
from scipy import ndimage

#: Radius of the disc that covers a unit square at any heading (sqrt(0.5) = 0.7071).
ROBOT_RADIUS = 0.71
_RES = 0.05  # clearance grid cell size
_MOTION_RES = 0.03  # OMPL validity checking resolution along motions, in units
_RECHECK_STEP = 0.01
_SLOPE = 0.5  # how fast the footprint may widen / must narrow near start and goal
_EPS = 1e-4
_MAX_BASE_CELLS = 4_000_000  # keep the static clearance of arenas up to 100 x 100 units


class PlanStatus(Enum):
    """Outcome of the last query."""

    EXACT = "exact"
    START_BLOCKED = "start_blocked"  # the start centre has (almost) no clearance
    GOAL_BLOCKED = "goal_blocked"  # the goal square would overlap something
    UNREACHABLE = "unreachable"  # the goal lies in another free region (e.g. a cavity)
    TIMEOUT = "timeout"  # no path within the check budget or the time limit
    RECHECK_FAILED = "recheck_failed"  # OMPL's path clipped an obstacle (never seen)


def _box_sdf(px: np.ndarray, py: np.ndarray, cx: float, cy: float, ca: float, sa: float):
    """Signed distance from points to a unit square centred at (cx, cy) rotated by (ca, sa)."""
    dx = px - cx
    dy = py - cy
    qx = np.abs(dx * ca + dy * sa) - 0.5
    qy = np.abs(-dx * sa + dy * ca) - 0.5
    outside = np.hypot(np.maximum(qx, 0.0), np.maximum(qy, 0.0))
    return outside + np.minimum(np.maximum(qx, qy), 0.0)


def _segments_sdf(px: np.ndarray, py: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Distance from points (shape S) to the nearest of the segments a[k] -> b[k]."""
    ab = b - a
    length2 = np.maximum(np.sum(ab * ab, axis=1), 1e-12)
    ex = px[..., None] - a[:, 0]
    ey = py[..., None] - a[:, 1]
    t = np.clip((ex * ab[:, 0] + ey * ab[:, 1]) / length2, 0.0, 1.0)
    return np.min(np.hypot(ex - t * ab[:, 0], ey - t * ab[:, 1]), axis=-1)


def _inside_polygon(px: np.ndarray, py: np.ndarray, poly: np.ndarray) -> np.ndarray:
    x0, y0 = poly[:, 0], poly[:, 1]
    x1, y1 = np.roll(x0, -1), np.roll(y0, -1)
    x, y = px[..., None], py[..., None]
    crosses = (y0 > y) != (y1 > y)
    with np.errstate(divide="ignore", invalid="ignore"):
        xi = x0 + (y - y0) * (x1 - x0) / (y1 - y0)
    return np.sum(crosses & (x < xi), axis=-1) % 2 == 1


class _Scene:
    """The obstacles of one query, with exact signed clearance of points."""

    def __init__(
        self,
        planner: ApproachPlanner,
        cells: np.ndarray,
        cell_angle: float,
        robots: np.ndarray,
    ) -> None:
        self.planner = planner
        self.cells = cells
        self.ca, self.sa = math.cos(cell_angle), math.sin(cell_angle)
        self.robots = robots

    def clearance(self, px: np.ndarray, py: np.ndarray) -> np.ndarray:
        """Exact distance from each point (1-D px, py) to the nearest obstacle (negative
        inside one); only obstacles near the points' bounding box are looked at."""
        p = self.planner
        c = np.minimum(np.minimum(px, p.width - px), np.minimum(py, p.height - py))
        if len(px) == 0:
            return c
        lo = np.array([px.min(), py.min()]) - p.cap - 1.0
        hi = np.array([px.max(), py.max()]) + p.cap + 1.0
        for poly, a, b in p.polygons:
            if np.any(poly.max(axis=0) < lo) or np.any(poly.min(axis=0) > hi):
                continue
            d = _segments_sdf(px, py, a, b)
            c = np.minimum(c, np.where(_inside_polygon(px, py, poly), -d, d))
        near = np.all((self.cells >= lo) & (self.cells <= hi), axis=1)
        if near.any():
            cx, cy = self.cells[near, 0], self.cells[near, 1]
            d = _box_sdf(px[:, None], py[:, None], cx, cy, self.ca, self.sa)
            c = np.minimum(c, d.min(axis=1))
        near = np.all((self.robots >= lo) & (self.robots <= hi), axis=1)
        if near.any():
            r = self.robots[near]
            dr = np.hypot(px[:, None] - r[:, 0], py[:, None] - r[:, 1])
            c = np.minimum(c, dr.min(axis=1) - p.robot_obstacle_radius)
        return c

    def stamp(self, field: np.ndarray, x0: float, y0: float, cap: float) -> None:
        """Lower field (cell clearances, origin x0, y0 on the _RES grid) by the organism cells
        and robots, touching only cells where the result can fall below cap."""
        reach_robot = cap + self.planner.robot_obstacle_radius
        cells = self.cells
        if len(cells) and self._on_grid_lattice(cells):
            self._stamp_lattice(field, x0, y0, cap)
        else:
            for cx, cy in cells:
                self._stamp_one(field, x0, y0, cx, cy, cap + math.sqrt(0.5), True)
        for rx, ry in self.robots:
            self._stamp_one(field, x0, y0, rx, ry, reach_robot, False)

    def _on_grid_lattice(self, cells: np.ndarray) -> bool:
        """Axis-aligned cells whose centres differ by whole grid steps share one template."""
        if abs(self.sa) > 1e-12:
            return False
        steps = (cells - cells[0]) / _RES
        return bool(np.all(np.abs(steps - np.round(steps)) < 1e-6))

    def _stamp_lattice(self, field: np.ndarray, x0: float, y0: float, cap: float) -> None:
        """One exact template of a unit square's clearance, shifted to every cell."""
        ny, nx = field.shape
        reach = cap + 0.5
        cx, cy = self.cells[0]
        i0 = math.floor((cx - reach - x0) / _RES)
        j0 = math.floor((cy - reach - y0) / _RES)
        size = math.ceil(2 * reach / _RES) + 2
        px = (x0 + (np.arange(i0, i0 + size) + 0.5) * _RES)[None, :]
        py = (y0 + (np.arange(j0, j0 + size) + 0.5) * _RES)[:, None]
        template = _box_sdf(px, py, cx, cy, 1.0, 0.0)
        shifts = np.round((self.cells - self.cells[0]) / _RES).astype(int)
        for di, dj in shifts:
            a0, b0 = i0 + di, j0 + dj
            a, b = max(a0, 0), max(b0, 0)
            a1, b1 = min(a0 + size, nx), min(b0 + size, ny)
            if a >= a1 or b >= b1:
                continue
            view = field[b:b1, a:a1]
            np.minimum(view, template[b - b0 : b1 - b0, a - a0 : a1 - a0], out=view)

    def _stamp_one(
        self, field: np.ndarray, x0: float, y0: float, cx: float, cy: float, reach: float, box: bool
    ) -> None:
        ny, nx = field.shape
        i0 = max(int((cx - reach - x0) / _RES), 0)
        i1 = min(int((cx + reach - x0) / _RES) + 1, nx)
        j0 = max(int((cy - reach - y0) / _RES), 0)
        j1 = min(int((cy + reach - y0) / _RES) + 1, ny)
        if i0 >= i1 or j0 >= j1:
            return
        px = (x0 + (np.arange(i0, i1) + 0.5) * _RES)[None, :]
        py = (y0 + (np.arange(j0, j1) + 0.5) * _RES)[:, None]
        if box:
            d = _box_sdf(px, py, cx, cy, self.ca, self.sa)
        else:
            d = np.hypot(px - cx, py - cy) - self.planner.robot_obstacle_radius
        view = field[j0:j1, i0:i1]
        np.minimum(view, d, out=view)


class ApproachPlanner:
    """OMPL RRTConnect (R2, disc footprint) around static obstacles, organism cells and
    sensed robots. One instance per run; ``plan`` may be called any number of times."""

    def __init__(
        self,
        width: float,
        height: float,
        *,
        static_obstacles: Sequence[np.ndarray] = (),
        robot_radius: float = ROBOT_RADIUS,
        robot_obstacle_radius: float = ROBOT_RADIUS,
        seed: int = 0,
        margin: float = 3.0,
        check_budget: int = 40_000,
        checks_per_second: float = 800_000.0,
    ) -> None:
        """``margin``: how far beyond the box of start, goal and organism a path may go;
        ``check_budget``: validity checks one query may spend (the deterministic limit of the
        search); ``checks_per_second`` lowers it for queries with a short time_limit."""
        self.width = float(width)
        self.height = float(height)
        self.robot_radius = float(robot_radius)
        self.robot_obstacle_radius = float(robot_obstacle_radius)
        self.seed = int(seed)
        self.margin = float(margin)
        self.check_budget = int(check_budget)
        self.checks_per_second = float(checks_per_second)
        self.polygons: list[tuple[np.ndarray, np.ndarray, np.ndarray]] = []
        for poly in static_obstacles:
            poly = np.asarray(poly, dtype=float)
            self.polygons.append((poly, poly, np.roll(poly, -1, axis=0)))
        # Grid lookups may be off by the cell half-diagonal, and OMPL checks motions only every
        # _MOTION_RES (the footprint radius changes with slope _SLOPE along it).
        self.pad = _RES * math.sqrt(0.5) + 0.5 * _MOTION_RES * (1.0 + _SLOPE) + _EPS
        self.cap = self.robot_radius + self.pad
        self.nx = max(math.ceil(self.width / _RES), 1)
        self.ny = max(math.ceil(self.height / _RES), 1)
        small = self.nx * self.ny <= _MAX_BASE_CELLS
        self.base = self._static_field(0, 0, self.nx, self.ny) if small else None
        self.last_status = PlanStatus.EXACT
        self.last_checks = 0
        self.counts: dict[PlanStatus, int] = dict.fromkeys(PlanStatus, 0)

    def _static_field(self, i0: int, j0: int, i1: int, j1: int) -> np.ndarray:
        """Clearance from walls and static obstacles (capped) of grid cells [i0, i1) x
        [j0, j1): the whole arena once at construction, or one window per query when the
        arena is too large to keep (more than _MAX_BASE_CELLS cells)."""
        xs = (np.arange(i0, i1) + 0.5) * _RES
        ys = (np.arange(j0, j1) + 0.5) * _RES
        field = np.minimum(
            np.minimum(xs, self.width - xs)[None, :], np.minimum(ys, self.height - ys)[:, None]
        )
        field = np.minimum(field, self.cap + 1.0).astype(np.float64)
        for poly, a, b in self.polygons:
            lo = poly.min(axis=0) - self.cap - _RES
            hi = poly.max(axis=0) + self.cap + _RES
            a0, b0 = max(int(lo[0] / _RES), i0), max(int(lo[1] / _RES), j0)
            a1, b1 = min(int(hi[0] / _RES) + 1, i1), min(int(hi[1] / _RES) + 1, j1)
            if a0 >= a1 or b0 >= b1:
                continue
            px = xs[a0 - i0 : a1 - i0][None, :]
            py = ys[b0 - j0 : b1 - j0][:, None]
            d = _segments_sdf(px, py, a, b)
            d = np.where(_inside_polygon(px, py, poly), -d, d)
            view = field[b0 - j0 : b1 - j0, a0 - i0 : a1 - i0]
            np.minimum(view, d, out=view)
        return field

    # ------------------------------------------------------------------ the query
    def plan(
        self,
        start: tuple[float, float, float],
        goal: tuple[float, float, float],
        *,
        blocked_cells: Sequence[tuple[float, float]] = (),
        robots: np.ndarray | None = None,
        time_limit: float = 0.05,
        cell_angle: float = 0.0,
    ) -> np.ndarray | None:
        """Waypoints (m, 2) from start to goal (both included exactly), collision-free for the
        disc footprint (narrowed near start and goal, see the module docstring), or None when
        the goal is blocked or unreachable or no path was found; ``last_status`` says which.

        ``blocked_cells``: centres of the organism's unit squares (rotated by ``cell_angle``);
        ``robots``: (k, 2) centres of the robots the planning robot senses (not itself)."""
        sx, sy = float(start[0]), float(start[1])
        gx, gy = float(goal[0]), float(goal[1])
        if not all(map(math.isfinite, (sx, sy, gx, gy))):
            raise ValueError(f"start and goal must be finite, got {start} and {goal}")
        cells = np.asarray(blocked_cells, dtype=float).reshape(-1, 2)
        rob = np.zeros((0, 2)) if robots is None else np.asarray(robots, dtype=float)
        rob = rob.reshape(-1, 2)
        scene = _Scene(self, cells, cell_angle, rob)
        path, status = self._plan(scene, sx, sy, gx, gy, time_limit)
        self.last_status = status
        self.counts[status] += 1
        return path

    def _plan(
        self, scene: _Scene, sx: float, sy: float, gx: float, gy: float, time_limit: float
    ) -> tuple[np.ndarray | None, PlanStatus]:
        ends = scene.clearance(np.array([sx, gx]), np.array([sy, gy]))
        slack = self._slack()
        c_start = min(self.robot_radius, float(ends[0]) - slack)
        c_goal = min(self.robot_radius, float(ends[1]) - slack)
        if c_start <= 0.02:
            return None, PlanStatus.START_BLOCKED
        # The goal must leave room for the unit square itself (axis-aligned arrival).
        if float(ends[1]) < 0.5 - 1e-9 or c_goal <= 0.02:
            return None, PlanStatus.GOAL_BLOCKED
        funnel = (sx, sy, c_start, gx, gy, c_goal)

        budget = min(self.check_budget, max(int(time_limit * self.checks_per_second), 1000))
        deadline = time.perf_counter() + 5.0 * time_limit + 0.1
        status = PlanStatus.UNREACHABLE
        for window in self._windows(scene, sx, sy, gx, gy):
            path, status = self._plan_in(scene, window, funnel, budget, deadline)
            if path is not None:
                return path, status
        return None, status

    def _plan_in(
        self,
        scene: _Scene,
        window: tuple[float, float, float, float],
        funnel: tuple[float, ...],
        budget: int,
        deadline: float,
    ) -> tuple[np.ndarray | None, PlanStatus]:
        x0, y0, x1, y1 = window
        i0, j0 = int(x0 / _RES), int(y0 / _RES)
        i1 = min(math.ceil(x1 / _RES), self.nx)
        j1 = min(math.ceil(y1 / _RES), self.ny)
        if self.base is not None:
            field = self.base[j0:j1, i0:i1].copy()
        else:
            field = self._static_field(i0, j0, i1, j1)
        ox, oy = i0 * _RES, j0 * _RES
        scene.stamp(field, ox, oy, self.cap)
        if not self._connected(field, ox, oy, funnel):
            return None, PlanStatus.UNREACHABLE
        seed = self._query_seed(funnel, scene, (i0, j0, i1, j1))
        raw = self._ompl(field, ox, oy, (i0, j0, i1, j1), funnel, seed, budget, deadline)
        if raw is None:
            return None, PlanStatus.TIMEOUT
        raw[0] = funnel[0:2]
        raw[-1] = funnel[3:5]
        if not self.check_path(raw, scene=scene, funnel=funnel):
            return None, PlanStatus.RECHECK_FAILED
        return raw, PlanStatus.EXACT

    @property
    def end_slack(self) -> float:
        """How much clearance a path may give up near its start and goal (see ``_slack``)."""
        return self._slack()

    def _slack(self) -> float:
        """Clearance held back at start and goal so that the grid (looked up at cell centres,
        up to a half-diagonal away, where the funnel is up to _SLOPE times that wider) still
        sees them as free."""
        return _RES * math.sqrt(0.5) * (1.0 + _SLOPE) + self.pad + _EPS

    def _windows(
        self, scene: _Scene, sx: float, sy: float, gx: float, gy: float
    ) -> list[tuple[float, float, float, float]]:
        """Where to plan: first the box around start, goal and organism plus the margin; then,
        if that box is smaller, a wider one (a way round a large static obstacle): the whole
        arena when its grid is kept, else the box grown by 10 units."""
        xs = [sx, gx, *(scene.cells[:, 0] - 0.71), *(scene.cells[:, 0] + 0.71)]
        ys = [sy, gy, *(scene.cells[:, 1] - 0.71), *(scene.cells[:, 1] + 0.71)]
        boxes = []
        for m in (self.margin, self.margin + 10.0):
            boxes.append(
                (
                    max(min(xs) - m, 0.0),
                    max(min(ys) - m, 0.0),
                    min(max(xs) + m, self.width),
                    min(max(ys) + m, self.height),
                )
            )
        full = (0.0, 0.0, self.width, self.height)
        wide = full if self.base is not None else boxes[1]
        return [boxes[0], wide] if boxes[0] != wide else [wide]

    def _radius(self, px: np.ndarray, py: np.ndarray, funnel: tuple[float, ...]) -> np.ndarray:
        sx, sy, cs, gx, gy, cg = funnel
        r = np.minimum(
            cs + _SLOPE * np.hypot(px - sx, py - sy), cg + _SLOPE * np.hypot(px - gx, py - gy)
        )
        return np.minimum(r, self.robot_radius)

    def _connected(
        self, field: np.ndarray, ox: float, oy: float, funnel: tuple[float, ...]
    ) -> bool:
        """Whether start and goal lie in one free region of the grid (4-connected)."""
        ny, nx = field.shape
        free = field - self.pad >= self.robot_radius
        # The footprint is narrower only within (r - c) / slope of start and goal.
        sx, sy, cs, gx, gy, cg = funnel
        for cx, cy, c in ((sx, sy, cs), (gx, gy, cg)):
            reach = (self.robot_radius - c) / _SLOPE + _RES
            i0, i1 = (
                max(int((cx - reach - ox) / _RES), 0),
                min(int((cx + reach - ox) / _RES) + 1, nx),
            )
            j0, j1 = (
                max(int((cy - reach - oy) / _RES), 0),
                min(int((cy + reach - oy) / _RES) + 1, ny),
            )
            if i0 >= i1 or j0 >= j1:
                continue
            px = (ox + (np.arange(i0, i1) + 0.5) * _RES)[None, :]
            py = (oy + (np.arange(j0, j1) + 0.5) * _RES)[:, None]
            free[j0:j1, i0:i1] |= field[j0:j1, i0:i1] - self.pad >= self._radius(px, py, funnel)
        labels, _ = ndimage.label(free)  # 4-connected: a diagonal touch is no passage
        ls = labels[min(int((sy - oy) / _RES), ny - 1), min(int((sx - ox) / _RES), nx - 1)]
        lg = labels[min(int((gy - oy) / _RES), ny - 1), min(int((gx - ox) / _RES), nx - 1)]
        return bool(ls != 0 and ls == lg)

    def _query_seed(
        self, funnel: tuple[float, ...], scene: _Scene, window: tuple[int, int, int, int]
    ) -> int:
        """OMPL seed for one query: a hash of the planner seed and every input of the query."""
        h = hashlib.blake2b(digest_size=8)
        head = [self.seed, *funnel, scene.ca, scene.sa, *window]
        h.update(np.array(head, dtype=np.float64).tobytes())
        h.update(np.ascontiguousarray(scene.cells, dtype=np.float64).tobytes())
        h.update(b"|")
        h.update(np.ascontiguousarray(scene.robots, dtype=np.float64).tobytes())
        return int.from_bytes(h.digest(), "little") % (2**31 - 1) + 1

    def _ompl(
        self,
        field: np.ndarray,
        ox: float,
        oy: float,
        window: tuple[int, int, int, int],
        funnel: tuple[float, ...],
        seed: int,
        budget: int,
        deadline: float,
    ) -> np.ndarray | None:
        """RRTConnect on the grid; the OMPL objects live only inside this call."""
        ou.setLogLevel(ou.LOG_NONE)
        ou.RNG.setSeed(seed)
        ny, nx = field.shape
        i0, j0, i1, j1 = window
        space = ob.RealVectorStateSpace(2)
        bounds = ob.RealVectorBounds(2)
        bounds.setLow(0, i0 * _RES)
        bounds.setHigh(0, i1 * _RES)
        bounds.setLow(1, j0 * _RES)
        bounds.setHigh(1, j1 * _RES)
        space.setBounds(bounds)
        ss = og.SimpleSetup(space)
        lookup = memoryview(np.ascontiguousarray(field, dtype=np.float64).reshape(-1))
        pad, r0, inv = self.pad, self.robot_radius, 1.0 / _RES
        sx, sy, cs, gx, gy, cg = funnel
        hypot = math.hypot
        checks = [0]

        def valid(state: object) -> bool:
            checks[0] += 1
            x = state[0]  # type: ignore[index]
            y = state[1]  # type: ignore[index]
            ix = int((x - ox) * inv)
            iy = int((y - oy) * inv)
            if ix < 0 or iy < 0 or ix >= nx or iy >= ny:
                return False
            c = lookup[iy * nx + ix] - pad
            if c >= r0:
                return True
            return c >= cs + _SLOPE * hypot(x - sx, y - sy) or c >= cg + _SLOPE * hypot(
                x - gx, y - gy
            )

        ss.setStateValidityChecker(valid)
        si = ss.getSpaceInformation()
        si.setStateValidityCheckingResolution(_MOTION_RES / space.getMaximumExtent())
        start = space.allocState()
        start[0], start[1] = sx, sy
        goal = space.allocState()
        goal[0], goal[1] = gx, gy
        ss.setStartAndGoalStates(start, goal)
        ss.setPlanner(og.RRTConnect(si))

        def stop() -> bool:
            return checks[0] >= budget or time.perf_counter() > deadline

        solved = ss.solve(ob.PlannerTerminationCondition(stop))
        self.last_checks = checks[0]
        if not solved or not ss.haveExactSolutionPath():
            return None
        path = ss.getSolutionPath()
        simplifier = og.PathSimplifier(si)
        simplifier.reduceVertices(path)
        simplifier.partialShortcutPath(path)
        out = np.array(
            [(path.getState(k)[0], path.getState(k)[1]) for k in range(path.getStateCount())]
        )
        del path, simplifier, ss, si, space
        return out

    # ------------------------------------------------------------------ re-check
    def check_path(
        self,
        path: np.ndarray,
        *,
        scene: _Scene | None = None,
        funnel: tuple[float, ...] | None = None,
        blocked_cells: Sequence[tuple[float, float]] = (),
        robots: np.ndarray | None = None,
        cell_angle: float = 0.0,
    ) -> bool:
        """Independent check of a path against the exact geometry: every point along every
        segment, sampled each 0.01 units, keeps the footprint's clearance (the funnel near
        the path's own start and goal included)."""
        path = np.asarray(path, dtype=float)
        if scene is None:
            cells = np.asarray(blocked_cells, dtype=float).reshape(-1, 2)
            rob = np.zeros((0, 2)) if robots is None else np.asarray(robots, dtype=float)
            scene = _Scene(self, cells, cell_angle, rob.reshape(-1, 2))
        if funnel is None:
            ends = scene.clearance(path[[0, -1], 0], path[[0, -1], 1])
            slack = self._slack()
            funnel = (
                path[0, 0],
                path[0, 1],
                min(self.robot_radius, float(ends[0]) - slack),
                path[-1, 0],
                path[-1, 1],
                min(self.robot_radius, float(ends[1]) - slack),
            )
        pts = [path[:1]]
        for a, b in itertools.pairwise(path):
            k = max(math.ceil(float(np.hypot(*(b - a))) / _RECHECK_STEP), 1)
            t = np.arange(1, k + 1)[:, None] / k
            pts.append(a + t * (b - a))
        p = np.concatenate(pts)
        clear = scene.clearance(p[:, 0], p[:, 1])
        need = self._radius(p[:, 0], p[:, 1], funnel)
        return bool(np.all(clear >= need - 1e-9))
