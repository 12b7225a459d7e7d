"""SE2 approach paths for a square differential-drive robot: a lattice search, then smoothing.

The robot is a unit square that turns in place and drives straight. States are (node, heading)
on a grid of ``res``-spaced nodes aligned with the organism's lattice, headings the four axis
directions. A straight move to the next node needs the (axis-aligned) square free at both
nodes, which for a step shorter than the square is exactly its swept area; a 90-degree turn
needs the disc the square sweeps (radius sqrt(0.5) plus ``turn_margin``) free. The search runs
backwards from the approach pose (the cell in front of the docking side, facing it), so every
path ends with a straight run along the docking side's normal from the last node where a turn
is possible: the pre-dock pose. The start, which lies anywhere, joins the lattice by turning in
place and driving straight to a node (the swept oriented rectangle checked exactly) where the
square can turn, or which it reaches already on the node's heading.

The lattice path is then shortened: from each vertex, the farthest later node where a turn is
possible that a straight drive reaches (swept oriented rectangle free) becomes the next
vertex; the final run from the pre-dock pose is kept as it is. The path the robot follows is
the vertices: turn in place at each, drive straight to the next.

Obstacles and motions are checked by ``shapec.sim.footprint.SquareFootprint`` (shared with the
OMPL planner): arena walls, static polygons, the organism's unit squares (with
``organism_slack`` of allowed contact so that a one-cell channel between two docked modules
admits a square), and the robots the planning robot senses as discs of
``robot_obstacle_radius`` (a little under the 0.707 that covers a square at any heading: a robot
in a diagonal cell would otherwise close the cell beside it). Robots that touch the start are
dropped (the planning robot is pressed against them; it will bump and replan if they stay). A
start too cramped to turn in first drives straight, forwards or backwards, to the nearest point
where it can turn.

The search runs in growing windows (around start and goal, around the organism too, the whole
arena). An exhausted search proves the pose unreachable for this footprint and motion model
(``PlanStatus.UNREACHABLE``) when it never reached past its window's edge (a bigger window
adds nothing), or in the whole arena; before a bigger window, a bounded forward fill from the
start proves the start enclosed (every state it reaches lies inside the window, the goal not
among them). Neither exit changes a path or an outcome of searching every window. The search is
deterministic (no random numbers; ties broken by insertion order) and limited by
``max_expansions``, not the clock.
"""

from __future__ import annotations

import heapq
import math
from collections.abc import Sequence

import numpy as np

from shapec.lattice import AXIS_ANGLES, AXIS_STEPS, angle_gap
from shapec.lattice import wrap as _wrap
from shapec.sim.footprint import ApproachPlan, PlanStatus, SquareFootprint


def axis_heading(angle: float) -> int | None:
    """The axis heading index (0 +x, 1 +y, 2 -x, 3 -y) of a world angle, None if off-axis."""
    k = round(_wrap(angle) / (math.pi / 2)) % 4
    return k if angle_gap(angle, AXIS_ANGLES[k]) < 1e-3 else None


class LatticePlanner(SquareFootprint):
    """Approach paths for the oriented unit square (see the module docstring). One instance per
    run; ``plan`` may be called any number of times."""

    def __init__(
        self,
        width: float,
        height: float,
        *,
        static_obstacles: Sequence[np.ndarray] = (),
        seed: int = 0,
        res: float = 0.5,
        margin: float = 4.0,
        organism_slack: float = 0.05,
        turn_margin: float = 0.05,
        wall_margin: float = 0.03,
        robot_obstacle_radius: float = 0.68,
        turn_cost: float = 1.0,
        max_expansions: int = 200_000,
        enclosed_states: int = 20_000,
        early_exit: bool = True,
        compiled: bool = True,
    ) -> None:
        """``res``: node spacing (a divisor of the lattice's 1); ``margin``: how far beyond the
        box of start and goal the first search window reaches; ``turn_cost``: a quarter turn
        costs as much as driving this far; ``enclosed_states``: the bound on the forward fill
        that proves a start enclosed; ``early_exit=False`` searches every window to exhaustion
        instead (the reference the early exits are tested against: same paths, same
        outcomes); ``compiled``: an arena without static polygons is searched by the compiled
        kernel (``shapec.sim.lattice_kernels``, the same answer bit for bit; False: this
        module's Python, the reference it is tested against); ``seed`` is accepted for the
        planner protocol (the search draws no random numbers)."""
        if not (0.0 < res <= 1.0) or abs(1.0 / res - round(1.0 / res)) > 1e-9:
            raise ValueError(f"res must divide 1, got {res}")
        super().__init__(
            width,
            height,
            static_obstacles=static_obstacles,
            organism_slack=organism_slack,
            turn_margin=turn_margin,
            wall_margin=wall_margin,
            robot_obstacle_radius=robot_obstacle_radius,
        )
        self.res = float(res)
        self.margin = float(margin)
        self.turn_cost = float(turn_cost)
        self.max_expansions = int(max_expansions)
        self.seed = int(seed)
        self._static_cache: dict[tuple[float, float], np.ndarray] = {}
        self.last_expansions = 0
        self.last_leaked = False  # the last search reached past its window's edge
        self.join_reach = 2.5  # the start joins lattice nodes within this distance
        self.enclosed_states = int(enclosed_states)
        self.early_exit = bool(early_exit)
        self.compiled = bool(compiled) and not self.polygons
        self._kernel: tuple | None = None  # (plan_query, its fixed arguments)
        if self.compiled:  # numba's start-up when the planner is built, not at a query
            self._kernel = self._load_kernel()

    # ------------------------------------------------------------------ geometry
    def _static_nodes(self, ox: float, oy: float) -> np.ndarray:
        """Static clearance of every arena node of the grid with this offset (cached)."""
        key = (round(ox % self.res, 6), round(oy % self.res, 6))
        if key not in self._static_cache:
            x0, y0 = key
            xs = x0 + self.res * np.arange(int((self.width - x0) / self.res) + 1)
            ys = y0 + self.res * np.arange(int((self.height - y0) / self.res) + 1)
            if self.polygons:
                field = self._static_clearance(
                    np.broadcast_to(xs[None, :], (len(ys), len(xs))).ravel(),
                    np.broadcast_to(ys[:, None], (len(ys), len(xs))).ravel(),
                ).reshape(len(ys), len(xs))
            else:
                field = np.full((len(ys), len(xs)), np.inf)
            self._static_cache[key] = field
        return self._static_cache[key]

    # ------------------------------------------------------------------ the query
    def keep(self, q: ApproachPlan) -> None:
        """``plan`` notes the query's expansions and whether its search leaked past the
        window's edge."""
        self.last_expansions, self.last_leaked = q.effort, q.leaked

    def solve(
        self,
        start: tuple[float, float, float],
        goal: tuple[float, float, float],
        *,
        blocked_cells: Sequence[tuple[float, float]] | np.ndarray = (),
        robots: np.ndarray | None = None,
        time_limit: float = 0.05,
        cell_angle: float = 0.0,
    ) -> ApproachPlan:
        """Vertices (m, 2) from start to goal (both included exactly): turn in place at each,
        drive straight to the next; the last segment runs along the goal heading. No path
        when the goal is blocked or unreachable or the expansion budget ran out (the
        outcome's status says which). The planner itself is not changed (its static
        clearance memo aside): robots may share it.

        ``goal``'s heading must be an axis direction and ``cell_angle`` a multiple of 90
        degrees (the organism is axis-aligned); ``time_limit`` is accepted for the planner
        protocol (the search is limited by expansions)."""
        (sx, sy, sphi), (gx, gy, gphi), cells, rob = self.query_inputs(
            start, goal, blocked_cells, robots
        )
        hg = axis_heading(gphi)
        if hg is None or axis_heading(cell_angle) is None:
            raise ValueError("the lattice planner needs an axis-aligned goal and organism")
        if self.compiled:
            return self._solve_compiled(sx, sy, sphi, gx, gy, hg, cells, rob)
        q = ApproachPlan()
        start_xy = np.array([sx, sy])
        first = start_xy
        if not self.turn_free(start_xy, cells, rob):
            # Too close to something to turn: first drive straight, forwards or backwards.
            first = self.straight_out(start_xy, sphi, cells, rob)
        path, q.status = self._plan(first, sphi, np.array([gx, gy]), hg, cells, rob, q)
        if path is not None and first is not start_xy:
            path = np.vstack([start_xy[None, :], path])
        q.path = path
        return q

    def _solve_compiled(
        self, sx: float, sy: float, sphi: float, gx: float, gy: float, hg: int,
        cells: np.ndarray, rob: np.ndarray,
    ) -> ApproachPlan:  # fmt: skip
        """``solve`` by the compiled kernel (no static polygons): the same outcome."""
        if self._kernel is None:
            self._kernel = self._load_kernel()
        plan_query, params, axis, block_free, block_turn = self._kernel
        code, path, prx, pry, effort, leaked = plan_query(
            sx, sy, sphi, gx, gy, hg, np.ascontiguousarray(cells), np.ascontiguousarray(rob),
            params, axis, block_free, block_turn, self.max_expansions, self.enclosed_states,
            self.early_exit,
        )
        if code < 0:
            raise ValueError("organism cells must lie on the planner's lattice")
        q = ApproachPlan(status=_STATUS_OF_CODE[code], effort=int(effort), leaked=bool(leaked))
        if len(path):
            q.path = path
            q.predock = (float(prx), float(pry))
        return q

    def _load_kernel(self) -> tuple:
        """The kernel and its fixed arguments: the float parameters (computed here, as the
        Python computes them) and the organism cells' stamps."""
        from shapec.sim import lattice_kernels as lk  # numba: loaded on the first query

        p = np.zeros(lk.N_FLOATS)
        tr, r, res = self.turn_radius, self.robot_obstacle_radius, self.res
        p[lk.F_WIDTH], p[lk.F_HEIGHT], p[lk.F_WM] = self.width, self.height, self.wall_margin
        p[lk.F_SLACK], p[lk.F_TR], p[lk.F_R], p[lk.F_RES] = self.organism_slack, tr, r, res
        p[lk.F_MARGIN], p[lk.F_TC], p[lk.F_REACH] = self.margin, self.turn_cost, self.join_reach
        p[lk.F_TURN_R] = tr + r  # turn_free's disc against a robot
        p[lk.F_RT2] = (r + tr) ** 2  # _Grid's turn test (Python's pow, not a product)
        p[lk.F_REACH_GRID] = r + tr + res
        block_free, block_turn = _cell_stamps(res, self.organism_slack, tr)
        kernel = (lk.plan_query, p, np.array(AXIS_ANGLES), block_free, block_turn)
        lk.warm(kernel)
        return kernel

    def _windows(self, s: np.ndarray, g: np.ndarray, cells: np.ndarray) -> list[tuple]:
        boxes = []
        lo, hi = np.minimum(s, g), np.maximum(s, g)
        boxes.append((lo - self.margin, hi + self.margin))
        if len(cells):
            lo2 = np.minimum(lo, cells.min(axis=0) - 1.0)
            hi2 = np.maximum(hi, cells.max(axis=0) + 1.0)
            boxes.append((lo2 - self.margin, hi2 + self.margin))
        boxes.append((np.array([0.0, 0.0]), np.array([self.width, self.height])))
        out: list[tuple] = []
        for blo, bhi in boxes:
            box = self.clip_box(blo, bhi)
            if not out or box != out[-1]:
                out.append(box)
        return out

    def _plan(
        self,
        s: np.ndarray,
        sphi: float,
        g: np.ndarray,
        hg: int,
        cells: np.ndarray,
        rob: np.ndarray,
        q: ApproachPlan,
    ) -> tuple[np.ndarray | None, PlanStatus]:
        status = PlanStatus.UNREACHABLE
        q.effort = 0
        for k, window in enumerate(self._windows(s, g, cells)):
            grid = _Grid(self, window, g, cells, rob)
            gi, gj = grid.index(g)
            if not grid.inside(gi, gj) or not grid.free[gj][gi]:
                return None, PlanStatus.GOAL_BLOCKED
            if (
                k > 0
                and self.early_exit
                and self._start_enclosed(grid, s, sphi, (gi, gj, hg), cells, rob)
            ):
                return None, PlanStatus.UNREACHABLE
            found = self._search(grid, s, sphi, (gi, gj, hg), cells, rob, q)
            if found is None:
                status = (
                    PlanStatus.TIMEOUT
                    if q.effort >= self.max_expansions
                    else PlanStatus.UNREACHABLE
                )
                if status is PlanStatus.TIMEOUT or (self.early_exit and not q.leaked):
                    # A search that never reached past the window's edge explored everything
                    # the goal is reachable from: a bigger window adds nothing.
                    break
                continue
            return self._smooth(grid, s, found, cells, rob, q), PlanStatus.EXACT
        return None, status

    def _joins(
        self, grid: _Grid, s: np.ndarray, cells: np.ndarray, rob: np.ndarray
    ) -> list[tuple[int, int, int]]:
        """The states the start joins the lattice at (as the search accepts them): free
        nodes within reach that a straight drive from the start reaches, at every heading
        where the square can turn there, else along the drive's direction only."""
        res, reach = self.res, self.join_reach
        sx, sy = float(s[0]), float(s[1])
        i0 = max(math.floor((sx - reach - grid.ox) / res), 0)
        i1 = min(math.ceil((sx + reach - grid.ox) / res) + 1, grid.nx)
        j0 = max(math.floor((sy - reach - grid.oy) / res), 0)
        j1 = min(math.ceil((sy + reach - grid.oy) / res) + 1, grid.ny)
        out: list[tuple[int, int, int]] = []
        for j in range(j0, j1):
            for i in range(i0, i1):
                px, py = grid.ox + i * res, grid.oy + j * res
                dist = math.hypot(px - sx, py - sy)
                if dist > reach or not grid.free[j][i]:
                    continue
                if not self.segment_free(s, np.array([px, py]), cells, rob, skip_start=0.3):
                    continue
                if dist < 1e-6 or grid.turn[j][i]:
                    out.extend((i, j, hd) for hd in range(4))
                    continue
                ang = math.atan2(py - sy, px - sx)
                out.extend((i, j, hd) for hd in range(4) if angle_gap(ang, AXIS_ANGLES[hd]) < 0.05)
        return out

    def _start_enclosed(
        self,
        grid: _Grid,
        s: np.ndarray,
        sphi: float,
        goal: tuple[int, int, int],
        cells: np.ndarray,
        rob: np.ndarray,
    ) -> bool:
        """Whether the states the start reaches (forwards, from where it joins the lattice)
        are all inside this window, at most ``enclosed_states`` of them, and exclude the goal:
        then no window reaches the goal. False when unsure (the fill left the window or grew
        past the bound)."""
        free, turn = grid.free, grid.turn
        nx, ny = grid.nx, grid.ny
        seen = set(self._joins(grid, s, cells, rob))
        stack = list(seen)
        while stack:
            st = stack.pop()
            if st == goal:
                return False
            i, j, hd = st
            dx, dy = AXIS_STEPS[hd]
            ni, nj = i + dx, j + dy
            nexts: list[tuple[int, int, int]] = []
            if 0 <= ni < nx and 0 <= nj < ny:
                if free[nj][ni]:
                    nexts.append((ni, nj, hd))
            elif grid.wall_free(ni, nj):
                return False  # leaves the window
            if turn[j][i]:
                nexts.append((i, j, (hd + 1) % 4))
                nexts.append((i, j, (hd + 3) % 4))
            for nst in nexts:
                if nst not in seen:
                    seen.add(nst)
                    stack.append(nst)
            if len(seen) > self.enclosed_states:
                return False
        return True

    def _search(
        self,
        grid: _Grid,
        s: np.ndarray,
        sphi: float,
        goal: tuple[int, int, int],
        cells: np.ndarray,
        rob: np.ndarray,
        q: ApproachPlan,
    ) -> list[tuple[int, int, int]] | None:
        """Backward A* from the goal state to a node the start joins; the state sequence from
        the entry node to the goal, or None (the query's effort counted in ``q``)."""
        res, tc = self.res, self.turn_cost
        free, turn = grid.free, grid.turn
        nx, ny = grid.nx, grid.ny
        ox, oy = grid.ox, grid.oy
        sx, sy = float(s[0]), float(s[1])
        reach = self.join_reach
        leaked = False
        best_g: dict[tuple[int, int, int], float] = {goal: 0.0}
        nxt: dict[tuple[int, int, int], tuple[int, int, int] | None] = {goal: None}
        joins: dict[tuple[int, int], float | None] = {}
        heap: list[tuple[float, int, float, tuple[int, int, int]]] = []
        count = 0

        def h(i: int, j: int) -> float:
            return math.hypot(ox + i * res - sx, oy + j * res - sy)

        heapq.heappush(heap, (h(goal[0], goal[1]), count, 0.0, goal))
        best: tuple[float, tuple[int, int, int]] | None = None
        expansions = q.effort
        while heap:
            f, _, gc, st = heapq.heappop(heap)
            if best is not None and f >= best[0]:
                break
            if gc > best_g.get(st, math.inf):
                continue
            expansions += 1
            if expansions > self.max_expansions:
                q.effort = expansions
                q.leaked = True
                return None
            i, j, hd = st
            px, py = ox + i * res, oy + j * res
            dist = math.hypot(px - sx, py - sy)
            if dist <= reach:
                key = (i, j)
                if key not in joins:
                    ok = self.segment_free(s, np.array([px, py]), cells, rob, skip_start=0.3)
                    joins[key] = dist if ok else None
                if joins[key] is not None:
                    if dist < 1e-6:
                        cost = gc + tc * _quarter_turns(sphi, AXIS_ANGLES[hd])
                        total = cost
                    else:
                        ang = math.atan2(py - sy, px - sx)
                        aligned = angle_gap(ang, AXIS_ANGLES[hd]) < 0.05
                        if aligned or turn[j][i]:
                            total = (
                                gc + dist + tc * (_quarter_turns(sphi, ang)
                                                  + _quarter_turns(ang, AXIS_ANGLES[hd]))
                            )  # fmt: skip
                        else:
                            total = math.inf
                    if best is None or total < best[0]:
                        best = (total, st)
            # Predecessors: a forward move from the node behind, or a turn here.
            dx, dy = AXIS_STEPS[hd]
            pi_, pj = i - dx, j - dy
            preds: list[tuple[tuple[int, int, int], float]] = []
            if 0 <= pi_ < nx and 0 <= pj < ny:
                if free[pj][pi_]:
                    preds.append(((pi_, pj, hd), res))
            elif not leaked and grid.wall_free(pi_, pj):
                leaked = True  # a bigger window might continue here
            if turn[j][i]:
                preds.append(((i, j, (hd + 1) % 4), tc))
                preds.append(((i, j, (hd + 3) % 4), tc))
            for pst, cost in preds:
                ng = gc + cost
                if ng < best_g.get(pst, math.inf):
                    best_g[pst] = ng
                    nxt[pst] = st
                    count += 1
                    heapq.heappush(heap, (ng + h(pst[0], pst[1]), count, ng, pst))
        q.effort = expansions
        q.leaked = leaked
        if best is None:
            return None
        seq = [best[1]]
        while (following := nxt[seq[-1]]) is not None:
            seq.append(following)
        return seq

    def _smooth(
        self,
        grid: _Grid,
        s: np.ndarray,
        seq: list[tuple[int, int, int]],
        cells: np.ndarray,
        rob: np.ndarray,
        q: ApproachPlan,
    ) -> np.ndarray:
        """Vertices from the start to the goal: the lattice states shortened by straight drives
        between nodes where the square can turn; the final run from the pre-dock pose kept."""
        # Collapse turns: one node per position, with whether a turn happens there.
        nodes: list[tuple[int, int]] = []
        for i, j, _ in seq:
            if not nodes or nodes[-1] != (i, j):
                nodes.append((i, j))
        pts = [grid.point(i, j) for i, j in nodes]
        goal_h = seq[-1][2]
        # The pre-dock pose: the last node on the final run (same heading as the goal) where
        # the square can turn, or the start of the run.
        run = len(seq) - 1
        while run > 0 and seq[run - 1][2] == goal_h and seq[run - 1][:2] != seq[run][:2]:
            run -= 1
        first = nodes.index(seq[run][:2])
        pre = first
        for k in range(len(nodes) - 1, first - 1, -1):
            i, j = nodes[k]
            if grid.turn[j][i]:
                pre = k
                break
        # The entry node (nodes[0]) joins the start straight; shortcut from the start on.
        out = [s.copy()]
        cur_pt, cur_k = s, -1
        arrival: np.ndarray | None = None  # direction of arrival where no turn is possible
        while cur_k < pre:
            chosen = cur_k + 1
            for k in range(pre, cur_k + 1, -1):
                i, j = nodes[k]
                if k != pre and not grid.turn[j][i]:
                    continue
                d = pts[k] - cur_pt
                if arrival is not None and abs(d[0] * arrival[1] - d[1] * arrival[0]) > 1e-9:
                    continue  # would need a turn where the square cannot turn
                if self.segment_free(cur_pt, pts[k], cells, rob, 0.3 if cur_k < 0 else 0.0):
                    chosen = k
                    break
            d = pts[chosen] - cur_pt
            i, j = nodes[chosen]
            turnable = grid.turn[j][i]
            arrival = None if turnable else d / max(float(np.hypot(*d)), 1e-12)
            out.append(pts[chosen])
            cur_pt, cur_k = pts[chosen], chosen
        if pre != len(nodes) - 1:
            out.append(pts[-1])
        q.predock = (float(pts[pre][0]), float(pts[pre][1]))
        path = np.array(out, dtype=float)
        # Drop vertices that repeat (the start on a node).
        keep = np.ones(len(path), dtype=bool)
        keep[1:] = np.hypot(*np.diff(path, axis=0).T) > 1e-9
        return path[keep]


def _quarter_turns(a: float, b: float) -> float:
    return angle_gap(b, a) / (math.pi / 2)


def _cell_stamps(res: float, slack: float, tr: float) -> tuple[np.ndarray, np.ndarray]:
    """The nodes around an organism cell (offsets -k..k nodes, k = ceil((0.5 + tr) / res) + 1)
    that the cell blocks for the square (beyond the slack) and for its turning disc."""
    k = math.ceil((0.5 + tr) / res) + 1
    off = np.arange(-k, k + 1) * res
    DX, DY = np.meshgrid(off, off)
    block_free = (np.abs(DX) < 1.0 - slack) & (np.abs(DY) < 1.0 - slack)
    qx, qy = np.maximum(np.abs(DX) - 0.5, 0.0), np.maximum(np.abs(DY) - 0.5, 0.0)
    return block_free, qx * qx + qy * qy < tr * tr


#: ``lattice_kernels.plan_query``'s outcome codes.
_STATUS_OF_CODE = {
    0: PlanStatus.EXACT, 1: PlanStatus.GOAL_BLOCKED, 2: PlanStatus.UNREACHABLE,
    3: PlanStatus.TIMEOUT,
}  # fmt: skip


class _Grid:
    """One search window: node positions and the free / turn masks (lists of lists)."""

    def __init__(
        self,
        planner: LatticePlanner,
        window: tuple[float, float, float, float],
        g: np.ndarray,
        cells: np.ndarray,
        rob: np.ndarray,
    ) -> None:
        res = planner.res
        x0, y0, x1, y1 = window
        # Nodes are aligned with the goal (and so with the organism's lattice).
        i_lo = math.ceil((x0 - g[0]) / res - 1e-9)
        j_lo = math.ceil((y0 - g[1]) / res - 1e-9)
        self.ox = float(g[0] + i_lo * res)
        self.oy = float(g[1] + j_lo * res)
        self.nx = max(math.floor((x1 - self.ox) / res + 1e-9) + 1, 1)
        self.ny = max(math.floor((y1 - self.oy) / res + 1e-9) + 1, 1)
        self.res = res
        xs = self.ox + res * np.arange(self.nx)
        ys = self.oy + res * np.arange(self.ny)
        X, Y = np.meshgrid(xs, ys)
        wm, tr = planner.wall_margin, planner.turn_radius
        W, H = planner.width, planner.height
        self.wm, self.width, self.height = wm, W, H
        free = (wm <= X - 0.5) & (W - wm >= X + 0.5) & (wm <= Y - 0.5) & (H - wm >= Y + 0.5)
        turn = (X - tr >= wm) & (X + tr <= W - wm) & (Y - tr >= wm) & (Y + tr <= H - wm)
        if planner.polygons:
            static = planner._static_nodes(self.ox, self.oy)
            si = round((self.ox - self.ox % res) / res)
            sj = round((self.oy - self.oy % res) / res)
            patch = static[sj : sj + self.ny, si : si + self.nx]
            if patch.shape != free.shape:  # a window at the arena's edge: compute directly
                patch = planner._static_clearance(X.ravel(), Y.ravel()).reshape(X.shape)
            free &= patch >= planner.static_need
            turn &= patch >= tr + 0.05
        if len(cells):
            self._stamp_cells(free, turn, cells, planner)
        r = planner.robot_obstacle_radius
        for rx, ry in rob:
            reach = r + tr + res
            i0 = max(int((rx - reach - self.ox) / res), 0)
            i1 = min(int((rx + reach - self.ox) / res) + 2, self.nx)
            j0 = max(int((ry - reach - self.oy) / res), 0)
            j1 = min(int((ry + reach - self.oy) / res) + 2, self.ny)
            if i0 >= i1 or j0 >= j1:
                continue
            dx = np.abs(X[j0:j1, i0:i1] - rx)
            dy = np.abs(Y[j0:j1, i0:i1] - ry)
            qx, qy = np.maximum(dx - 0.5, 0.0), np.maximum(dy - 0.5, 0.0)
            free[j0:j1, i0:i1] &= qx * qx + qy * qy >= r * r
            turn[j0:j1, i0:i1] &= dx * dx + dy * dy >= (r + tr) ** 2
        self.free: list[list[bool]] = free.tolist()
        self.turn: list[list[bool]] = (turn & free).tolist()

    def _stamp_cells(
        self, free: np.ndarray, turn: np.ndarray, cells: np.ndarray, planner: LatticePlanner
    ) -> None:
        """Block nodes whose square overlaps an organism cell (beyond the slack) or whose
        turning disc reaches into one."""
        res, tr = self.res, planner.turn_radius
        k = math.ceil((0.5 + tr) / res) + 1
        block_free, block_turn = _cell_stamps(res, planner.organism_slack, tr)
        fi = (cells[:, 0] - self.ox) / res
        fj = (cells[:, 1] - self.oy) / res
        ci, cj = np.round(fi).astype(int), np.round(fj).astype(int)
        if np.any(np.abs(fi - ci) > 1e-6) or np.any(np.abs(fj - cj) > 1e-6):
            raise ValueError("organism cells must lie on the planner's lattice")
        # Only cells whose stamp reaches into the window change anything.
        near = (ci >= -k) & (ci < self.nx + k) & (cj >= -k) & (cj < self.ny + k)
        ci, cj = ci[near], cj[near]
        for mask, target in ((block_free, free), (block_turn, turn)):
            dj, di = np.nonzero(mask)
            ii = (ci[:, None] + di[None, :] - k).ravel()
            jj = (cj[:, None] + dj[None, :] - k).ravel()
            ok = (ii >= 0) & (ii < self.nx) & (jj >= 0) & (jj < self.ny)
            target[jj[ok], ii[ok]] = False

    def index(self, p: np.ndarray) -> tuple[int, int]:
        return (
            round((float(p[0]) - self.ox) / self.res),
            round((float(p[1]) - self.oy) / self.res),
        )

    def inside(self, i: int, j: int) -> bool:
        return 0 <= i < self.nx and 0 <= j < self.ny

    def wall_free(self, i: int, j: int) -> bool:
        """Whether the node (i, j), in or beyond the window, keeps the square off the arena
        walls (so a window reaching further could hold it free)."""
        x, y = self.ox + i * self.res, self.oy + j * self.res
        return (
            self.wm <= x - 0.5 <= self.width - self.wm - 1.0
            and self.wm <= y - 0.5 <= self.height - self.wm - 1.0
        )

    def point(self, i: int, j: int) -> np.ndarray:
        return np.array([self.ox + i * self.res, self.oy + j * self.res])


__all__ = ["LatticePlanner", "axis_heading"]
