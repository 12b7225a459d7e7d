"""Execute a grid plan (A*) in the DAM's pymunk world: formation time and distance in DAM units.

Each robot drives its planned cells with the thesis' P-controller (v = gain_v Px',
w = gain_w Py', clipped to the DAM robots' speed limits, with the DAM's speed floor so the last
centimetres do not crawl). Robots do not wait for a global clock: the plan's order is kept with
an action dependency graph (Hönig et al., 2019): a robot may start its move into a cell only
once the robot that left that cell before it in the plan has arrived in its next cell. So no two
robots are ever in one cell, and a sequential plan (the joint A*, one robot per step) runs with
every move that does not depend on another at once. A robot that has made its last move settles
onto its exact cell pose (heading snapped to the lattice, as the DAM's docking latch aligns a
module) whenever nothing touches it, and gives way along its axis when a neighbour turning in
the next cell brushes it (a square sweeps 0.21 sizes beyond its cell when it turns); when all
have arrived, all dock (static), and that moment is the formation time.

Grid cells map to the world as ``(x, row) -> (origin_x + x + 0.5, origin_y + height - row -
0.5)`` (maps have y = row from the top, the world y up); by default the arena has a free ring
of one size around the grid, since a square robot pressed against a wall cannot turn. Robots
start facing along their first move. Distances are reported in metres
(``robot_size_m`` per robot size), like the DAM former's.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from scipy import sparse
from scipy.sparse.csgraph import connected_components

from shapec.sim.world import World
from shapec.trace import Event, SimTrace

STATE_NAMES = ["Waiting", "Moving", "Arrived", "InOrganism"]
_WAITING, _MOVING, _ARRIVED, _DOCKED = 0, 1, 2, 3


@dataclass(frozen=True)
class ExecConfig:
    """Controller and world parameters; the defaults are the DAM former's (a test keeps them
    equal to DamConfig's: the A* former does not import the DAM former)."""

    dt: float = 0.05
    gain_v: float = 0.5
    gain_w: float = 0.9
    max_speed: float = 3.0
    max_turn: float = 3.0
    min_speed: float = 0.5
    arrive_tolerance: float = 0.15  # a move is done this close to the cell centre [sizes]
    heading_tolerance_deg: float = 30.0  # drive only when the axis is this well aligned
    turn_delay_limit: float = 5.0  # a turn waits at most this long for its neighbours [s]
    timeout: float = 400.0  # simulated seconds
    sample_period: float = 0.2
    robot_size_m: float = 0.1


@dataclass
class ExecResult:
    """An executed plan: status, timing, distances, overlap and a trace for the recorder."""

    status: str  # formed | timeout
    sim_time: float
    distances_m: np.ndarray  # (N,) metres driven per robot
    max_overlap: float
    trace: SimTrace
    final_cells: list[tuple[int, int]]  # grid cells the robots docked in
    events: list[Event] = field(default_factory=list)

    def stats(self) -> dict[str, Any]:
        d = self.distances_m
        return {
            "exec_status": self.status,
            "sim_time_s": round(self.sim_time, 6),
            "mean_distance": float(d.mean()) if d.size else 0.0,
            "min_distance": float(d.min()) if d.size else 0.0,
            "max_distance": float(d.max()) if d.size else 0.0,
            "max_overlap": round(self.max_overlap, 6),
        }


@dataclass(frozen=True)
class _Move:
    robot: int
    step: int  # the plan step at which the move starts
    src: tuple[int, int]
    dst: tuple[int, int]


def plan_moves(paths: np.ndarray) -> list[list[_Move]]:
    """Each robot's moves (waits dropped), in order."""
    p = np.asarray(paths, dtype=np.int64)
    out: list[list[_Move]] = []
    for i in range(p.shape[1]):
        moves = []
        for t in range(p.shape[0] - 1):
            a, b = tuple(p[t, i]), tuple(p[t + 1, i])
            if a != b:
                moves.append(_Move(i, t, (int(a[0]), int(a[1])), (int(b[0]), int(b[1]))))
        out.append(moves)
    return out


def dependencies(moves: list[list[_Move]]) -> list[list[tuple[int, int]]]:
    """For each robot's k-th move, the (robot, move index) that must be finished first.

    A move into cell c at step t waits for the latest departure from c at a step <= t, if
    another robot made it; earlier departures follow transitively. Robots that rotate through
    a cycle of cells in one step would wait on each other forever: inside such a cycle the
    same-step waits are dropped and the robots move together.
    """
    departures: dict[tuple[int, int], list[tuple[int, int, int]]] = {}
    for i, ms in enumerate(moves):
        for k, m in enumerate(ms):
            departures.setdefault(m.src, []).append((m.step, i, k))
    for lst in departures.values():
        lst.sort()
    deps: list[list[tuple[int, int]]] = [[[] for _ in ms] for ms in moves]  # type: ignore[misc]
    for i, ms in enumerate(moves):
        for k, m in enumerate(ms):
            before = [d for d in departures.get(m.dst, []) if d[0] <= m.step]
            if before and before[-1][1] != i:
                deps[i][k].append((before[-1][1], before[-1][2]))  # type: ignore[union-attr]
    _break_same_step_cycles(moves, deps)  # type: ignore[arg-type]
    return deps  # type: ignore[return-value]


def _break_same_step_cycles(
    moves: list[list[_Move]], deps: list[list[list[tuple[int, int]]]]
) -> None:
    ids = {(i, k): n for n, (i, k) in enumerate(
        (i, k) for i, ms in enumerate(moves) for k in range(len(ms)))}  # fmt: skip
    rows, cols = [], []
    for (i, k), n in ids.items():
        for j, kj in deps[i][k]:
            if moves[j][kj].step == moves[i][k].step:
                rows.append(n)
                cols.append(ids[(j, kj)])
    if not rows:
        return
    g = sparse.csr_matrix((np.ones(len(rows)), (rows, cols)), shape=(len(ids), len(ids)))
    _, label = connected_components(g, directed=True, connection="strong")
    sizes = np.bincount(label)
    for (i, k), n in ids.items():
        if sizes[label[n]] > 1:
            deps[i][k] = [
                (j, kj) for j, kj in deps[i][k]
                if not (moves[j][kj].step == moves[i][k].step and label[ids[(j, kj)]] == label[n])
            ]  # fmt: skip


def snap_heading(phi: float) -> float:
    """The nearest lattice angle (a multiple of 90 degrees), in [-pi, pi)."""
    q = round(phi / (math.pi / 2)) * (math.pi / 2)
    return (q + math.pi) % (2 * math.pi) - math.pi


def execute_plan(
    paths: np.ndarray,
    width: int,
    height: int,
    *,
    obstacles: np.ndarray | None = None,
    origin: tuple[float, float] | None = None,
    arena: tuple[float, float] | None = None,
    headings: np.ndarray | None = None,
    config: ExecConfig | None = None,
) -> ExecResult:
    """Drive ``paths[t, i]`` (grid cells, rows from the top) in a World; see the module doc."""
    cfg = config or ExecConfig()
    p = np.asarray(paths, dtype=np.int64)
    n = p.shape[1]
    # A free ring of one size around the grid: a square robot next to a wall cannot turn.
    ox, oy = origin if origin is not None else (1.0, 1.0)
    aw, ah = arena if arena is not None else (width + 2 * ox, height + 2 * oy)

    def centre(cell: tuple[int, int]) -> tuple[float, float]:
        return ox + cell[0] + 0.5, oy + (height - 1 - cell[1]) + 0.5

    blocked = obstacles if obstacles is not None else np.zeros((0, 2), dtype=np.int64)
    polys = [_cell_square(*centre((int(x), int(y)))) for x, y in blocked]
    world = World(aw, ah, dt=cfg.dt, obstacles=polys, max_speed=cfg.max_speed,
                  max_turn=cfg.max_turn)  # fmt: skip
    moves = plan_moves(p)
    start_phi = headings if headings is not None else _first_move_headings(moves)
    for i in range(n):
        world.add_robot(*centre((int(p[0, i, 0]), int(p[0, i, 1]))), float(start_phi[i]))
    deps = dependencies(moves)
    done = np.zeros(n, dtype=np.int64)  # moves finished per robot
    total = np.array([len(ms) for ms in moves])
    events: list[Event] = []
    state = np.full(n, _WAITING)
    times, poses_s, states_s = [], [], []
    next_sample = 0.0
    tol = cfg.arrive_tolerance
    face_tol = math.radians(cfg.heading_tolerance_deg)
    state[total == 0] = _ARRIVED
    was_turning = np.zeros(n, dtype=bool)  # robots turning in place in the last step
    was_driving = np.zeros(n, dtype=bool)  # and robots driving
    delayed_since = np.full(n, math.inf)  # when each robot began to delay its turn
    while True:
        t = world.time
        if t >= next_sample - 1e-9:
            times.append(t)
            poses_s.append(world.poses())
            states_s.append(state.copy())
            next_sample += cfg.sample_period
        if (state == _ARRIVED).all():
            _dock_all(world, [centre(tuple(int(c) for c in p[-1, i])) for i in range(n)])
            state[:] = _DOCKED
            times.append(t)
            poses_s.append(world.poses())
            states_s.append(state.copy())
            status = "formed"
            break
        if t >= cfg.timeout:
            status = "timeout"
            events.append(Event(t, "timeout", f"plan not executed within {cfg.timeout:g} s",
                                level="WARN"))  # fmt: skip
            break
        poses = world.poses()
        bumped = world.bumped()
        v = np.zeros(n)
        w = np.zeros(n)
        turning = np.zeros(n, dtype=bool)
        for i in range(n):
            k = int(done[i])
            ms = moves[i]
            # Finish every move whose cell the robot has reached (passing through counts).
            while k < total[i] and _reached(poses[i], centre(ms[k].dst), ms[k], tol):
                k += 1
            done[i] = k
            if k == total[i]:
                # Arrived: hold the cell (a turning neighbour may push it) until all arrive.
                if state[i] != _ARRIVED:
                    state[i] = _ARRIVED
                    events.append(Event(t, "arrived", f"robot {i} in its cell {ms[-1].dst}",
                                        robot=i))  # fmt: skip
                final = centre(tuple(int(c) for c in p[-1, i]))
                if not bumped[i] and _off_pose(poses[i], final):
                    _settle(world, i, final)
                continue
            target, moving = _target(i, k, ms, deps, done, centre)
            state[i] = _MOVING if moving else _WAITING
            m = ms[k]
            axis = (float(m.dst[0] - m.src[0]), float(m.src[1] - m.dst[1])) if moving else None
            v[i], w[i] = _control(poses[i], target, axis, cfg, face_tol, tol)
            if moving and axis is not None and _off_axis(float(poses[i, 2]), axis, face_tol):
                waits_on_me = np.zeros(n, dtype=bool)
                for j in range(n):
                    kj = int(done[j])
                    if state[j] == _WAITING and kj < total[j] and (i, k) in deps[j][kj]:
                        waits_on_me[j] = True
                standing = (state == _WAITING) & ~waits_on_me
                if t - delayed_since[i] < cfg.turn_delay_limit and _turn_blocked(
                    i, poses, centre(m.src), was_turning | turning, was_driving | standing
                ):
                    v[i] = w[i] = 0.0  # delay the turn until the neighbours are clear
                    if not math.isfinite(delayed_since[i]):
                        delayed_since[i] = t
                else:
                    turning[i] = True
            else:
                delayed_since[i] = math.inf
        _yield_to_pushes(world, state, v, w, cfg)
        world.set_velocity(v, w)
        world.step()
        was_turning, was_driving = turning, np.abs(v) > 0.05
    dist = world.distance_travelled() * cfg.robot_size_m
    trace = SimTrace(
        times=np.array(times), poses=np.stack(poses_s), states=np.stack(states_s),
        state_names=list(STATE_NAMES), arena=(aw, ah), obstacles=polys,
        goal_cells=[centre((int(x), int(y))) for x, y in p[-1]],
        goal_headings=[math.pi / 2] * n, events=events,
    )  # fmt: skip
    final = [tuple(int(c) for c in p[-1, i]) for i in range(n) if state[i] == _DOCKED]
    return ExecResult(status, float(world.time), dist, world.max_overlap(), trace,
                      final, events)  # type: ignore[arg-type]  # fmt: skip


def _off_axis(phi: float, axis: tuple[float, float], face_tol: float) -> bool:
    """Whether the robot must turn in place to drive along the axis (either way)."""
    err = (phi - math.atan2(axis[1], axis[0])) % math.pi
    return min(err, math.pi - err) > face_tol


def _turn_blocked(
    i: int,
    poses: np.ndarray,
    cell: tuple[float, float],
    turning: np.ndarray,
    driving: np.ndarray,
) -> bool:
    """A square turning in ``cell`` sweeps 0.21 sizes into its four edge neighbours: wait while
    one of them holds a robot that drives or waits (``driving``: it will move on) or a robot
    nearby is turning itself (two squares turning side by side lock each other). Arrived
    robots, and robots waiting for this one, are pushed and give way."""
    d = poses[:, :2] - np.asarray(cell)
    near = np.hypot(d[:, 0], d[:, 1]) < 1.6
    near[i] = False
    if np.any(near & turning):
        return True
    ax, ay = np.abs(d[:, 0]), np.abs(d[:, 1])
    beside = ((np.abs(ax - 1.0) < 0.75) & (ay < 0.75)) | ((np.abs(ay - 1.0) < 0.75) & (ax < 0.75))
    beside[i] = False
    return bool(np.any(beside & driving))


def _yield_to_pushes(
    world: World, state: np.ndarray, v: np.ndarray, w: np.ndarray, cfg: ExecConfig
) -> None:
    """A waiting or arrived robot that is touched backs off along its own axis for a moment.

    A square robot turning in its cell sweeps 0.21 sizes into the next cells; a neighbour that
    held its ground with the same wheel force would block the turn for ever. Giving way along
    the axis (the only way a differential drive can) lets the turn finish; the neighbour's
    controller then drives it back to its cell centre.
    """
    normals = world.bump_normals()
    phi = world.poses()[:, 2]
    axis = np.stack([np.cos(phi), np.sin(phi)], axis=1)
    along = (normals * axis).sum(axis=1)  # > 0: the contact is in front
    idle = (state == _ARRIVED) | (state == _WAITING)
    give = idle & world.bumped() & (np.abs(along) > 0.3) & (np.abs(v) < 1e-9)
    v[give] = -np.sign(along[give]) * cfg.min_speed
    w[give] = 0.0


def _off_pose(pose: np.ndarray, cell: tuple[float, float]) -> bool:
    off = math.hypot(pose[0] - cell[0], pose[1] - cell[1])
    return off > 0.02 or abs(float(pose[2]) - snap_heading(float(pose[2]))) > 0.02


def _settle(world: World, i: int, cell: tuple[float, float]) -> None:
    """Put an arrived robot exactly on its cell pose (the docking latch's alignment), free."""
    world.dock(i, cell[0], cell[1], snap_heading(float(world.poses()[i, 2])))
    world.undock(i)


def _dock_all(world: World, cells: list[tuple[float, float]]) -> None:
    """Fix every robot at its cell centre with its heading snapped to the lattice."""
    poses = world.poses()
    for i, (x, y) in enumerate(cells):
        world.dock(i, x, y, snap_heading(float(poses[i, 2])))


def _first_move_headings(moves: list[list[_Move]]) -> np.ndarray:
    """Robots start facing along their first move (north if they never move): no first turn."""
    out = np.full(len(moves), math.pi / 2)
    for i, ms in enumerate(moves):
        if ms:
            dx, drow = ms[0].dst[0] - ms[0].src[0], ms[0].dst[1] - ms[0].src[1]
            out[i] = math.atan2(-drow, dx)
    return out


def _cell_square(cx: float, cy: float) -> np.ndarray:
    return np.array([[cx - 0.5, cy - 0.5], [cx + 0.5, cy - 0.5], [cx + 0.5, cy + 0.5],
                     [cx - 0.5, cy + 0.5]])  # fmt: skip


def _reached(pose: np.ndarray, goal: tuple[float, float], move: _Move, tol: float) -> bool:
    """At the cell centre, or level with it along the move's axis, a little off to the side."""
    dx, dy = goal[0] - pose[0], goal[1] - pose[1]
    if math.hypot(dx, dy) < tol:
        return True
    ux, uy = move.dst[0] - move.src[0], -(move.dst[1] - move.src[1])  # rows grow downwards
    along = dx * ux + dy * uy  # > 0: the centre is still ahead
    side = abs(dx * uy - dy * ux)
    # Pushed sideways by a turning neighbour, a robot cannot correct without turning itself:
    # within 0.3 of the centre line it counts as in the cell.
    return along <= tol and side < 0.3


def _target(
    i: int,
    k: int,
    ms: list[_Move],
    deps: list[list[tuple[int, int]]],
    done: np.ndarray,
    centre: Any,
) -> tuple[tuple[float, float], bool]:
    """The carrot: the farthest cell of the robot's released straight run, or its own cell."""

    def released(m: int) -> bool:
        return all(done[j] > kj for j, kj in deps[i][m])

    if not released(k):
        return centre(ms[k].src), False
    direction = (ms[k].dst[0] - ms[k].src[0], ms[k].dst[1] - ms[k].src[1])
    last = k
    while last + 1 < len(ms) and released(last + 1):
        nxt = ms[last + 1]
        if (nxt.dst[0] - nxt.src[0], nxt.dst[1] - nxt.src[1]) != direction:
            break
        last += 1
    return centre(ms[last].dst), True


def _control(
    pose: np.ndarray,
    target: tuple[float, float],
    axis: tuple[float, float] | None,
    cfg: ExecConfig,
    face_tol: float,
    tol: float,
) -> tuple[float, float]:
    """The P-controller towards ``target`` along a lattice axis, forwards or backwards.

    Speed is the thesis' v = gain_v Px' (floored at the DAM's min_speed until within ``tol``);
    the heading is held on the move's axis (``axis``; None: the lattice axis nearest the
    robot's heading) with a small lean against the sideways offset, steered with gain_w, so a
    robot slides straight into a one-cell gap between two others. A robot whose heading is
    more than ``face_tol`` off the axis first turns in place (only when it must change cells:
    for corrections inside its cell it never sweeps its neighbours' cells).
    """
    x, y, phi = pose
    dx, dy = target[0] - x, target[1] - y
    if axis is None:
        a = snap_heading(phi)
        axis = (math.cos(a), math.sin(a))
    ax, ay = axis
    along = dx * ax + dy * ay  # distance still to go along the axis
    side = -dx * ay + dy * ax  # sideways offset of the target (left positive)
    forward = math.cos(phi) * ax + math.sin(phi) * ay >= 0.0  # else drive backwards
    drive = math.atan2(ay, ax) if forward else math.atan2(-ay, -ax)
    lean = max(-0.15, min(0.15, 0.5 * side)) * (1.0 if along >= 0 else -1.0)
    # The body turns with its direction of travel whichever way it drives: the same lean.
    err = (drive + lean - phi + math.pi) % (2 * math.pi) - math.pi
    dist = math.hypot(dx, dy)
    if dist < 0.5 * tol:
        return 0.0, float(np.clip(cfg.gain_w * err, -cfg.max_turn, cfg.max_turn))
    if abs(err) > face_tol and dist > 0.35:
        turn = math.copysign(max(abs(2.0 * cfg.gain_w * err), 0.3), err)
        return 0.0, float(np.clip(turn, -cfg.max_turn, cfg.max_turn))
    fx = dx * math.cos(phi) + dy * math.sin(phi)  # Px': the target ahead of the robot
    v = cfg.gain_v * fx
    if dist > tol:
        v = math.copysign(max(abs(v), cfg.min_speed), v)
    w = 2.0 * cfg.gain_w * err
    return (
        float(np.clip(v, -cfg.max_speed, cfg.max_speed)),
        float(np.clip(w, -cfg.max_turn, cfg.max_turn)),
    )


def execute_plan_on_map(
    problem: Any,
    paths: np.ndarray,
    config: ExecConfig | None = None,
    frame: dict[str, Any] | None = None,
) -> ExecResult:
    """Execute a plan of a ``GridProblem`` on its own map, or in ``frame`` (``execute_plan``'s
    origin, arena and headings) when given."""
    grid = problem.grid
    if frame is not None:
        return execute_plan(paths, grid.width, grid.height, config=config, **frame)
    return execute_plan(paths, grid.width, grid.height, obstacles=grid.obstacle_cells(),
                        config=config)  # fmt: skip
