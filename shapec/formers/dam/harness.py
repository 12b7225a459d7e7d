"""The DAM loop functions: own the world, sense, deliver messages, dock, collect, decide the end.

Like ARGoS' loop functions, the harness is the only part that sees the world
(``shapec.sim.world.World``). Each control tick it reads the poses, builds every robot's own
sensor readings (``SensorFrame``), delivers the messages sent in the previous tick (swarm
messages by range, the beacon only inside its half disc, bus messages to organism members),
runs the controllers, locks docking units (a docked robot is fixed at its exact lattice pose
relative to the seed), drives the wheels, steps the physics, and samples the trace and the
statistics. The run ends when the seed announces the organism complete (``formed``), when
too few working robots remain to finish it (``infeasible``, with the reason; fault injection) or
at the time limit (``timeout``). With ``faults`` (``shapec.formers.dam.faults``) the harness
calls the injector at its hooks: message delivery, sensor frames, wheel commands, docking.
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from shapec.compiler.dam import plan_list, sequence
from shapec.compiler.ir import SIDE_INDEX, Cell, Organism
from shapec.errors import InfeasibleError, OptionError
from shapec.formers.dam.config import DamConfig, parse_seed_at
from shapec.formers.dam.controller import (
    DOCKING,
    FLOCKING,
    LOCATE_BEACON,
    RECRUITING,
    STATE_NAMES,
    SensorFrame,
    SwarmController,
)
from shapec.formers.dam.faults import Faults, FaultSpec
from shapec.formers.dam.geometry import heading_angle, wrap_array
from shapec.formers.dam.messages import BusMessage, Kind, SwarmMessage
from shapec.formers.dam.obstacle_field import obstacle_field
from shapec.formers.dam.obstacles import clearance, map_obstacles
from shapec.formers.dam.organism import ModuleBrain
from shapec.formers.dam.reconfig import common_subtree
from shapec.formers.dam.streams import Streams
from shapec.maps import GridMap
from shapec.sim import sensing
from shapec.sim.world import World
from shapec.trace import Event, SimTrace

#: Pairwise distances are cheaper than a k-d tree below this many robots.
_PAIRWISE_MAX = 200


@dataclass
class DamResult:
    """A finished run: status, statistics, the trace, and what the validator needs."""

    status: str  # formed | timeout | infeasible
    organism: Organism
    config: DamConfig
    seed: int
    robots: int
    sim_time: float
    wall_s: float
    trace: SimTrace
    robot_stats: list[dict[str, Any]]
    organism_stats: dict[str, Any]
    final_cells: list[Cell]  # organism cells relative to the seed (lattice)
    max_overlap: float
    inside_arena: bool
    seed_pose: tuple[float, float, float]
    source: Organism | None = None  # --from organism, if a reconfiguration
    kept: int = 0  # modules of the source that stayed
    reason: str = ""  # why an infeasible run could not finish
    faults: FaultSpec | None = None
    fault_counts: dict[str, Any] | None = None  # what the injected faults did
    docked_robots: tuple[int, ...] = ()  # robot ids fixed to the organism at the end

    @property
    def recruit_attempts(self) -> int:
        return int(self.organism_stats["recruit_attempts"])


def _seed_place(
    cfg: DamConfig, cells: list[Cell], width: float, height: float
) -> tuple[float, float]:
    """Seed centre for the configured place; named places keep the organism's bounding box
    ``seed_wall_margin`` sizes from the nearest wall(s)."""
    place = parse_seed_at(cfg.seed_at)
    xs = [c[0] for c in cells]
    ys = [c[1] for c in cells]
    m = cfg.seed_wall_margin + 0.5
    if isinstance(place, tuple):
        x, y = place
    else:
        # center: the organism's bounding box in the middle of the arena
        x = width / 2.0 - (min(xs) + max(xs)) / 2.0
        y = height / 2.0 - (min(ys) + max(ys)) / 2.0
        if "left" in place:
            x = m - min(xs)
        if "right" in place:
            x = width - m - max(xs)
        if "top" in place:
            y = height - m - max(ys)
        if "bottom" in place:
            y = m - min(ys)
    for cx, cy in cells:
        if not (0.5 <= x + cx <= width - 0.5 and 0.5 <= y + cy <= height - 0.5):
            raise OptionError(
                "--seed-at",
                f"the organism does not fit in the {width:g} x {height:g} arena with the seed at "
                f"({x:g}, {y:g})",
            )
    return float(x), float(y)


class Harness:
    """One DAM run: build with the organism and config, then ``run()``."""

    def __init__(
        self,
        org: Organism,
        cfg: DamConfig,
        seed: int | np.random.Generator = 0,
        *,
        source: Organism | None = None,
        grid: GridMap | None = None,
        planner_factory: Callable[..., Any] | None = None,
        faults: FaultSpec | None = None,
    ) -> None:
        """``grid``: an obstacle map (MovingAI), stretched over the arena (else a random field
        when ``cfg.obstacle_density`` > 0); ``faults``: what to inject."""
        # A Generator made by default_rng(s) gives the same run as the int seed s.
        rng = seed if isinstance(seed, np.random.Generator) else np.random.default_rng(seed)
        seed = run_seed(rng)
        self.org, self.cfg, self.seed, self.source = org, cfg, seed, source
        self.fault_spec = faults if faults is not None and faults.active else None
        n = cfg.robots_for(len(org))
        need = max(len(org), len(source) if source else 0)
        if n < need:
            raise InfeasibleError(
                f"error: {n} robots cannot form {org.name!r} ({len(org)} modules"
                + (f", starting from {len(source)}" if source else "")
                + ")"
            )
        self.n = n
        cells = list(org.cells()) + (list(source.cells()) if source else [])
        self.width, self.height = cfg.arena_for(n)
        # An auto-sized arena also leaves room for the organism and a recruit range around it.
        room = 2.0 * (cfg.recruit_range + 1.0)
        if not cfg.arena_width:
            self.width = max(self.width, max(c[0] for c in cells) - min(c[0] for c in cells) + room)
        if not cfg.arena_height:
            self.height = max(
                self.height, max(c[1] for c in cells) - min(c[1] for c in cells) + room
            )
        sx, sy = _seed_place(cfg, cells, self.width, self.height)
        self.seed_pose = (sx, sy, math.pi / 2)
        start_rng, stream_rng = rng.spawn(2)
        fault_rng, field_rng = rng.spawn(2)  # later children: runs without them are unchanged
        if grid is None and cfg.obstacle_density > 0:
            centres = np.array([(sx + cx, sy + cy) for cx, cy in cells], dtype=float)
            grid = obstacle_field(
                self.width, self.height, cfg.obstacle_density, field_rng,
                cell=cfg.obstacle_cell, keep=centres, clear=cfg.approach_gap + 2.0,
            )  # fmt: skip
        self.obstacles = map_obstacles(grid, self.width, self.height) if grid is not None else []
        if self.obstacles:
            centres = np.array([(sx + cx, sy + cy) for cx, cy in cells], dtype=float)
            if clearance(centres, self.obstacles).min() < 0.75:
                raise OptionError(
                    "--map", "the organism overlaps an obstacle; choose another --seed-at"
                )
        self.streams = Streams(stream_rng, n)
        self.world = World(
            self.width, self.height, dt=cfg.dt, max_speed=cfg.max_speed, max_turn=cfg.max_turn,
            obstacles=self.obstacles,
        )  # fmt: skip
        self.locked = np.zeros((n, 4), dtype=bool)
        self.links: dict[tuple[int, int], tuple[int, int]] = {}
        planner = None
        if cfg.approach != "pcontrol":
            factory = planner_factory or (
                _lattice_planner if cfg.approach == "se2" else _default_planner
            )
            planner = factory(self.width, self.height, seed, self.obstacles)
        self.ctrl = SwarmController(n, cfg, self.streams, planner)
        self._place_robots(start_rng, cells)
        n_fixed = len(source) if source else 1
        self.faults = (
            Faults(self.fault_spec, n, fault_rng, list(range(n_fixed, n)))
            if self.fault_spec is not None
            else None
        )
        self._bus_backlog: list[BusMessage] = []
        self.reason = ""
        self._outbox: tuple[list[SwarmMessage], list[BusMessage]] = ([], [])
        self.events: list[Event] = []
        self.kept = 0
        self._start_organism()
        self._init_stats()

    # ------------------------------------------------------------------ setup
    def _lattice_pose(self, cell: Cell, heading: int) -> tuple[float, float, float]:
        sx, sy, _ = self.seed_pose
        return sx + cell[0], sy + cell[1], heading_angle(heading)

    def _place_robots(self, rng: np.random.Generator, cells: list[Cell]) -> None:
        cfg = self.cfg
        sx, sy, _ = self.seed_pose
        occupied = np.array([(sx + cx, sy + cy) for cx, cy in cells], dtype=float)
        start_cells = self.source.cells() if self.source else [(0, 0)]
        n_fixed = len(start_cells)
        for k, cell in enumerate(start_cells):
            # the modules of the start organism: robots 0..k, docked at their lattice poses
            heading = self.source.modules[k].heading if self.source else 0
            x, y, phi = self._lattice_pose(cell, heading)
            self.world.add_robot(x, y, phi)
        free = self.n - n_fixed
        starts = (
            self._line_starts(free, occupied)
            if cfg.start == "lines"
            else self._random_starts(rng, free, occupied)
        )
        for x, y, phi in starts:
            self.world.add_robot(x, y, phi)
        for k, cell in enumerate(start_cells):
            heading = self.source.modules[k].heading if self.source else 0
            self.world.dock(k, *self._lattice_pose(cell, heading))
        if self.source:
            for m in self.source.modules[1:]:
                assert m.parent is not None and m.side is not None
                self._link(m.parent, SIDE_INDEX[m.side], m.id)

    def _random_starts(
        self, rng: np.random.Generator, k: int, occupied: np.ndarray
    ) -> list[tuple[float, float, float]]:
        cfg = self.cfg
        margin = 1.0
        pts: list[tuple[float, float]] = []
        out = []
        tries = 0
        while len(out) < k:
            tries += 1
            if tries > 200_000:
                raise InfeasibleError(
                    f"error: cannot place {k} robots in a {self.width:g} x {self.height:g} arena"
                    " (set a larger arena_width/arena_height)"
                )
            x = rng.uniform(margin, self.width - margin)
            y = rng.uniform(margin, self.height - margin)
            if len(occupied) and np.min(np.hypot(*(occupied - (x, y)).T)) < 2.0:
                continue
            if self.obstacles and clearance(np.array([[x, y]]), self.obstacles)[0] < 0.9:
                continue
            if pts and np.min(np.hypot(*(np.array(pts) - (x, y)).T)) < cfg.start_clearance:
                continue
            pts.append((x, y))
            out.append((x, y, float(rng.uniform(-math.pi, math.pi))))
        return out

    def _line_starts(self, k: int, occupied: np.ndarray) -> list[tuple[float, float, float]]:
        """The thesis' two vertical lines, a quarter of the arena in from each side wall, facing
        inward, the robots split evenly; more lines (moving outward) when two cannot hold them."""
        spacing = max(self.cfg.start_clearance, 1.6)
        per_line = max(1, int((self.height - 2.0) // spacing))
        lines = max(2, -(-k // per_line))
        lines += lines % 2
        out: list[tuple[float, float, float]] = []
        for col in range(lines):
            left = col % 2 == 0
            depth = col // 2
            # a quarter of the arena in from each side wall, symmetric about the middle
            x0 = self.width / 4.0
            x = x0 - depth * spacing if left else self.width - x0 + depth * spacing
            count = -(-(k - len(out)) // (lines - col))
            y0 = self.height / 2 - (count - 1) * spacing / 2
            for j in range(count):
                y = y0 + j * spacing
                if len(occupied) and np.min(np.hypot(*(occupied - (x, y)).T)) < 2.0:
                    raise InfeasibleError(
                        "error: the start lines run through the organism; move the seed"
                    )
                out.append((x, y, 0.0 if left else math.pi))
        return out

    def _link(self, parent: int, side: int, child: int) -> None:
        self.locked[parent, side] = True
        self.locked[child, 0] = True
        self.links[(parent, side)] = (child, 0)
        self.links[(child, 0)] = (parent, side)

    def _unlink_all(self, robot: int) -> None:
        for side in range(4):
            other = self.links.pop((robot, side), None)
            if other is not None:
                self.links.pop(other, None)
                self.locked[other[0], other[1]] = False
            self.locked[robot, side] = False

    def _start_organism(self) -> None:
        cfg, ctrl = self.cfg, self.ctrl
        target_plan = tuple(plan_list(self.org))
        target_seq = tuple(sequence(self.org))
        if self.source is None:
            brain = self._brain(0, 0, (0, 0), 0, None)
            brain.members = {(0, 0): 0}
            if cfg.recruit == "sequential":
                fx = ctrl.seed_sequential(brain, target_plan)
            else:
                fx = ctrl.seed_parallel(brain, target_seq)
        else:
            src = self.source
            kept = common_subtree(src, self.org)
            self.kept = len(kept)
            members = {m.cell: m.id for m in src.modules}
            brains = []
            for m in src.modules:
                parent = m.parent
                brain = self._brain(m.id, m.id, m.cell, m.heading, parent)
                brain.members = dict(members)
                for c in src.children[m.id]:
                    side = SIDE_INDEX[src.modules[c].side or "F"]
                    brain.children[side] = c
                ctrl.add_module(brain)
                brains.append(brain)
            seed = brains[0]
            seed.target_plan, seed.target_sequence = target_plan, target_seq
            leaving = frozenset(m.id for m in src.modules if m.id not in kept)
            renumber = tuple(sorted(kept.items()))
            fx = ctrl.seed_reconfigure(seed, leaving, renumber)
        self._outbox = (list(fx.swarm), list(fx.bus))
        for kind, text, level in fx.events:
            self.events.append(Event(0.0, kind, text, 0, level))

    def _brain(
        self, robot: int, org_id: int, cell: Cell, heading: int, parent: int | None
    ) -> ModuleBrain:
        x, y, phi = self._lattice_pose(cell, heading)
        return ModuleBrain(robot, org_id, cell, heading, self.cfg, (x, y, phi), parent=parent)

    def _init_stats(self) -> None:
        n = self.n
        self.ticks_flock = np.zeros(n, dtype=np.int64)  # control ticks, exact
        self.ticks_recruit = np.zeros(n, dtype=np.int64)
        self.dist_flock = np.zeros(n)
        self.dist_recruit = np.zeros(n)
        self._last_dist = self.world.distance_travelled()
        self._bumped = np.zeros(n, dtype=bool)
        self._samples_t: list[float] = []
        self._samples_pose: list[np.ndarray] = []
        self._samples_state: list[np.ndarray] = []
        self._samples_target: list[tuple[float, float]] = []
        self._series: dict[str, list[float]] = {"modules_docked": [], "recruit_attempts": []}
        for name in STATE_NAMES:
            self._series[f"state/{name}"] = []
        self.approach_paths: list[tuple[float, int, np.ndarray]] = []

    # ------------------------------------------------------------------ sensing
    def _nearest(
        self, poses: np.ndarray, radius: float, cols: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """Distance and bearing from every robot to the nearest other robot among ``cols``."""
        n = len(poses)
        rows = np.arange(n)
        idx = np.flatnonzero(cols)
        if len(idx) == 0:
            return np.full(n, np.inf), np.zeros(n)
        if n > _PAIRWISE_MAX:
            from scipy.spatial import cKDTree

            tree = cKDTree(poses[idx, :2])
            k = min(2, len(idx))
            dist, where = tree.query(poses[:, :2], k=k, distance_upper_bound=float(radius))
            dist, where = dist.reshape(n, k), where.reshape(n, k)
            safe = np.minimum(where, len(idx) - 1)
            own = idx[safe[:, 0]] == rows
            d = (
                np.where(own, dist[:, -1], dist[:, 0])
                if k == 2
                else np.where(own, np.inf, dist[:, 0])
            )
            j = idx[np.where(own, safe[:, -1], safe[:, 0])]
        else:
            dx = poses[None, idx, 0] - poses[:, None, 0]
            dy = poses[None, idx, 1] - poses[:, None, 1]
            d2 = dx * dx + dy * dy
            d2[idx == rows[:, None]] = np.inf
            jj = np.argmin(d2, axis=1)
            d = np.sqrt(d2[rows, jj])
            j = idx[jj]
        b = wrap_array(
            np.arctan2(poses[j, 1] - poses[:, 1], poses[j, 0] - poses[:, 0]) - poses[:, 2]
        )
        far = ~(d <= radius)
        return np.where(far, np.inf, d), np.where(far, 0.0, b)

    def _pairwise(
        self, poses: np.ndarray, radius: float, docked: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, tuple[np.ndarray, np.ndarray]]:
        """Both proximity readings from one N x N distance matrix (small swarms): the nearest
        free robot within ``radius`` and the nearest organism surface, with bearings."""
        n = len(poses)
        rows = np.arange(n)
        dx = poses[None, :, 0] - poses[:, None, 0]
        dy = poses[None, :, 1] - poses[:, None, 1]
        d2 = dx * dx + dy * dy
        np.fill_diagonal(d2, np.inf)
        free = np.where(docked[None, :], np.inf, d2)
        fixed = np.where(docked[None, :], d2, np.inf)
        j = np.argmin(free, axis=1)
        k = np.argmin(fixed, axis=1)
        sel = np.concatenate([j, k])
        rr = np.concatenate([rows, rows])
        bear = wrap_array(np.arctan2(dy[rr, sel], dx[rr, sel]) - poses[rr, 2])
        d = np.sqrt(free[rows, j])
        far = ~(d <= radius)
        near = (np.where(far, np.inf, d), np.where(far, 0.0, bear[:n]))
        od = np.sqrt(fixed[rows, k]) - 0.5
        return near[0], near[1], (od, np.where(np.isfinite(od), bear[n:], 0.0))

    def _organism_distance(
        self, poses: np.ndarray, docked: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """Distance from each robot centre to the nearest organism module's surface (its
        centre distance less half a size: the organism is sensed like a wall) and its bearing."""
        idx = np.flatnonzero(docked)
        n = len(poses)
        if len(idx) == 0:
            return np.full(n, np.inf), np.zeros(n)
        dx = poses[None, idx, 0] - poses[:, None, 0]
        dy = poses[None, idx, 1] - poses[:, None, 1]
        d = np.hypot(dx, dy)
        d[idx == np.arange(n)[:, None]] = np.inf
        k = np.argmin(d, axis=1)
        rows = np.arange(n)
        b = wrap_array(np.arctan2(dy[rows, k], dx[rows, k]) - poses[:, 2])
        return d[rows, k] - 0.5, b

    def _sense(self, poses: np.ndarray) -> SensorFrame:
        cfg = self.cfg
        docked = self.world.docked()
        # Moving robots react to each other at the reaction distance; the static organism is
        # sensed like the walls and obstacles (else no robot could pass between it and a wall).
        if len(poses) <= _PAIRWISE_MAX:
            near_d, near_b, org = self._pairwise(poses, cfg.reaction_distance, docked)
        else:
            near_d, near_b = self._nearest(poses, cfg.reaction_distance, ~docked)
            org = self._organism_distance(poses, docked)
        wall_d, wall_b = sensing.wall_distance(poses, self.width, self.height)
        static = [org]
        if self.world.obstacles:
            static.append(sensing.obstacle_distance(poses, self.world.obstacles))
        for od, ob in static:
            closer = od < wall_d
            wall_d, wall_b = np.where(closer, od, wall_d), np.where(closer, ob, wall_b)
        normals = self.world.bump_normals()
        bump_b = wrap_array(np.arctan2(normals[:, 1], normals[:, 0]) - poses[:, 2])
        xy = poses[:, :2]

        def scan(i: int, radius: float) -> np.ndarray:
            d = np.hypot(xy[:, 0] - xy[i, 0], xy[:, 1] - xy[i, 1])
            d[i] = np.inf
            return xy[d <= radius].copy()

        frame = SensorFrame(
            pose=poses, near_dist=near_d, near_bearing=near_b, wall_dist=wall_d,
            wall_bearing=wall_b, bumped=self._bumped.copy(), bump_bearing=bump_b,
            locked=self.locked.copy(), scan=scan,
        )  # fmt: skip
        if self.faults is not None:
            self._fault_sensors(frame, poses)
        return frame

    def _fault_sensors(self, frame: SensorFrame, poses: np.ndarray) -> None:
        """The sensor-frame hook: noisy proximity, range sensor and beacon; wheel encoders."""
        f = self.faults
        assert f is not None
        frame.wheels_locked = f.failed.copy()
        if not f.spec.noisy:
            return
        frame.near_dist, frame.near_bearing = f.proximity(frame.near_dist, frame.near_bearing)
        frame.wall_dist, frame.wall_bearing = f.proximity(frame.wall_dist, frame.wall_bearing)
        frame.scan = f.scan(frame.scan, poses)
        frame.beacon_view = f.beacon_view(poses)

    # ------------------------------------------------------------------ messages
    def _deliver(
        self, poses: np.ndarray
    ) -> tuple[dict[int, list[SwarmMessage]], dict[int, list[BusMessage]]]:
        swarm, bus = self._outbox
        self._outbox = ([], [])
        s_in: dict[int, list[SwarmMessage]] = {}
        b_in: dict[int, list[BusMessage]] = {}
        xy = poses[:, :2]
        docked = self.world.docked()
        cfg = self.cfg
        for m in swarm:
            if m.to is not None:
                if math.hypot(xy[m.to, 0] - m.origin[0], xy[m.to, 1] - m.origin[1]) <= m.range:
                    s_in.setdefault(m.to, []).append(m)
                continue
            if m.kind == Kind.RECRUITMENT and m.beacon is not None:
                hit = sensing.in_beacon_sector(
                    xy, m.beacon.point, m.beacon.normal, m.range, cfg.recruit_half_angle
                )
                hit &= ~docked  # the IR beacon shines outward; members sit behind it
            else:
                hit = np.hypot(xy[:, 0] - m.origin[0], xy[:, 1] - m.origin[1]) <= m.range
            hit[m.sender] = False
            receivers = np.flatnonzero(hit)
            if self.faults is not None:
                receivers = receivers[self.faults.keep_swarm(len(receivers))]
            for r in receivers:
                s_in.setdefault(int(r), []).append(m)
        if self.faults is not None and self.faults.spec.bus_loss > 0:
            self._deliver_bus_lossy(bus, docked, b_in)
            return s_in, b_in
        for m in bus:
            if m.to is not None:
                if docked[m.to]:
                    b_in.setdefault(m.to, []).append(m)
                continue
            for r in np.flatnonzero(docked):
                if r != m.sender:
                    b_in.setdefault(int(r), []).append(m)
        return s_in, b_in

    def _deliver_bus_lossy(
        self, bus: list[BusMessage], docked: np.ndarray, b_in: dict[int, list[BusMessage]]
    ) -> None:
        """The organism bus with lost frames: each frame to each member is lost with the fault's
        probability and resent next tick (the wired bus acknowledges frames); a receiver's
        later frames wait behind a lost one, so each link keeps its order."""
        assert self.faults is not None
        frames = list(self._bus_backlog)
        for m in bus:
            if m.to is not None:
                frames.append(m)
            else:
                frames.extend(
                    dataclasses.replace(m, to=int(r)) for r in np.flatnonzero(docked)
                    if r != m.sender
                )  # fmt: skip
        self._bus_backlog = []
        stalled: set[int] = set()
        for m in frames:
            assert m.to is not None
            if not docked[m.to]:
                continue  # not (or no longer) on the bus
            if m.to in stalled or self.faults.bus_frame_lost():
                stalled.add(m.to)
                self._bus_backlog.append(m)
                continue
            b_in.setdefault(m.to, []).append(m)

    # ------------------------------------------------------------------ docking
    def _lock(self, t: float, robot: int, recruiter: int, side: int, cell: Cell, heading: int):
        x, y, phi = self._lattice_pose(cell, heading)
        px, py, pphi = self.world.poses()[robot]
        err = math.hypot(px - x, py - y)
        ang = abs((pphi - phi + math.pi) % (2 * math.pi) - math.pi)
        if self.world.docked()[robot] or err > 0.45 or ang > math.radians(15):
            self.events.append(
                Event(t, "lock_refused", f"robot {robot} is {err:.2f} from the dock pose", robot,
                      "ERROR")
            )  # fmt: skip
            return
        if self.faults is not None:
            # The docking hook: a failed robot never joins; an imprecise docking does not lock.
            if self.faults.failed[robot]:
                self.events.append(Event(t, "lock_refused", f"robot {robot} has failed", robot,
                                         "WARN"))  # fmt: skip
                return
            miss = self.faults.dock_error()
            if miss > self.faults.spec.dock_tolerance:
                self.faults.dock_failures += 1
                self.events.append(
                    Event(t, "dock_failed", f"robot {robot} docked {miss:.2f} off (tolerance "
                          f"{self.faults.spec.dock_tolerance:g})", robot, "WARN")
                )  # fmt: skip
                return
        self.world.dock(robot, x, y, phi)
        self._link(recruiter, side, robot)

    # ------------------------------------------------------------------ the loop
    def run(self, progress: Callable[[float, int], None] | None = None) -> DamResult:
        """Run to formation or the time limit; ``progress(sim_time, modules)`` now and then."""
        cfg = self.cfg
        wall0 = time.perf_counter()
        substeps = round(cfg.control_period / cfg.dt)
        max_ticks = math.ceil(cfg.timeout / cfg.control_period - 1e-9)
        sample_every = max(1, round(cfg.sample_period / cfg.control_period))
        status = "timeout"
        tick = 0
        t = 0.0
        self._sample(0.0)
        for tick in range(max_ticks):
            t = round(tick * cfg.control_period, 9)
            self._tick(t, tick, substeps)
            t_end = round((tick + 1) * cfg.control_period, 9)
            if (tick + 1) % sample_every == 0:
                self._sample(t_end)
            if progress is not None and tick % 50 == 0:
                progress(t_end, int(self.world.docked().sum()))
            if self.ctrl.formed:
                status = "formed"
                t = t_end
                break
            if self.faults is not None and self.faults.locked.any() and self._infeasible():
                status = "infeasible"
                t = t_end
                break
        else:
            t = max_ticks * cfg.control_period
        if not self._samples_t or self._samples_t[-1] < t - 1e-9:
            self._sample(t)
        kind = {"formed": "finished"}.get(status, status)
        why = f": {self.reason}" if self.reason else ""
        self.events.append(Event(t, kind, f"run {status} at {t:.1f} s{why}", None,
                                 "INFO" if status == "formed" else "WARN"))  # fmt: skip
        if progress is not None:
            progress(t, int(self.world.docked().sum()))
        return self._result(status, t, time.perf_counter() - wall0)

    def _infeasible(self) -> bool:
        """Too few working robots remain, or a failed robot stands on a missing goal cell;
        sets ``reason``."""
        assert self.faults is not None
        docked = self.world.docked()
        failed = self.faults.failed & ~docked
        working = int(np.count_nonzero(~docked & ~failed))
        have = int(np.count_nonzero(docked))
        need = len(self.org)
        if have + working < need:
            self.reason = (
                f"{int(failed.sum())} robots' wheels locked: {have} docked and {working} working "
                f"free robots cannot fill {need} modules"
            )
            return True
        if not failed.any():
            return False
        poses = self.world.poses()
        filled = set(self.final_cells())
        sx, sy, _ = self.seed_pose
        ids = np.flatnonzero(failed)
        fx, fy = poses[ids, 0] - sx, poses[ids, 1] - sy
        for m in self.org.modules:
            if m.cell in filled:
                continue
            # The cell itself, and the approach goal in front of it (the recruit drives in
            # from there along the parent-to-cell direction).
            spots = [(m.cell, "the goal cell")]
            if m.parent is not None:
                px, py = self.org.modules[m.parent].cell
                gap = 1.0 + self.cfg.approach_gap
                dx, dy = m.cell[0] - px, m.cell[1] - py
                spots.append(((px + gap * dx, py + gap * dy), "the approach to the goal cell"))
            for (cx, cy), what in spots:
                d = np.hypot(fx - cx, fy - cy)
                if d.min() < 0.8:
                    robot = int(ids[int(np.argmin(d))])
                    self.reason = f"robot {robot}'s wheels locked on {what} {m.cell}"
                    return True
        return False

    def _tick(self, t: float, tick: int, substeps: int) -> None:
        if self.faults is not None and self.faults.spec.lock:
            for robot, free in self.faults.update_wheels(t, self.world.docked()):
                where = "" if free else " (docked: no effect)"
                self.events.append(Event(t, "wheels_locked", f"robot {robot}: wheels locked{where}",
                                         robot, "WARN"))  # fmt: skip
        poses = self.world.poses()
        sensors = self._sense(poses)
        s_in, b_in = self._deliver(poses)
        act = self.ctrl.step(t, tick, sensors, s_in, b_in)
        self._outbox = (act.swarm, act.bus)
        for robot, kind, text, level in act.events:
            self.events.append(Event(t, kind, text, robot, level))
        for robot, path in act.planned:
            self.approach_paths.append((t, robot, path))
        for robot, recruiter, side, cell, heading in act.locks:
            self._lock(t, robot, recruiter, side, cell, heading)
        for robot in act.unlocks:
            self._unlink_all(robot)
            self.world.undock(robot)
        st = self.ctrl.state
        flock = st == FLOCKING
        recruiting = (st >= LOCATE_BEACON) & (st <= DOCKING)
        self.ticks_flock += flock
        self.ticks_recruit += recruiting
        v, w = act.v, act.w
        if self.faults is not None:
            v, w = self.faults.wheels(v, w)  # the wheel-command hook: locks and slip
        self.world.set_velocity(v, w)
        for _ in range(substeps):
            self.world.step()
        # Contacts persist while bodies touch: the last substep's bumps stand for the tick.
        self._bumped = self.world.bumped()
        dist = self.world.distance_travelled()
        inc = dist - self._last_dist
        self._last_dist = dist
        self.dist_flock += inc * flock
        self.dist_recruit += inc * recruiting

    def _sample(self, t: float) -> None:
        self._samples_t.append(t)
        self._samples_pose.append(self.world.poses())
        states = self.ctrl.state.copy()
        self._samples_state.append(states)
        target = (math.nan, math.nan)
        for i in sorted(self.ctrl.modules):
            goal = self.ctrl.modules[i].beacon_target()
            if goal is not None:
                target = goal
                break
        self._samples_target.append(target)
        counts = np.bincount(states, minlength=len(STATE_NAMES))
        for k, name in enumerate(STATE_NAMES):
            self._series[f"state/{name}"].append(float(counts[k]))
        self._series["modules_docked"].append(float(self.world.docked().sum()))
        self._series["recruit_attempts"].append(float(self.ctrl.recruit_attempts))

    # ------------------------------------------------------------------ results
    def final_cells(self) -> list[Cell]:
        """Lattice cells (relative to the seed) of every docked robot."""
        sx, sy, _ = self.seed_pose
        poses = self.world.poses()
        out = []
        for i in np.flatnonzero(self.world.docked()):
            out.append((round(poses[i, 0] - sx), round(poses[i, 1] - sy)))
        return sorted(out)

    def _result(self, status: str, t: float, wall: float) -> DamResult:
        cfg = self.cfg
        poses = self.world.poses()
        dist = self.world.distance_travelled()
        m = cfg.robot_size_m
        org_ids = {b.robot: b.org_id for b in self.ctrl.modules.values()}
        time_flock = np.round(self.ticks_flock * cfg.control_period, 9)
        time_recruit = np.round(self.ticks_recruit * cfg.control_period, 9)
        robots = []
        for i in range(self.n):
            robots.append({
                "id": i,
                "x": float(poses[i, 0]),
                "y": float(poses[i, 1]),
                "angle_deg": float(math.degrees(poses[i, 2])),
                "organism_id": org_ids.get(i, -1),
                "state": STATE_NAMES[int(self.ctrl.state[i])],
                "distance_m": float(dist[i] * m),
                "distance_flocking_m": float(self.dist_flock[i] * m),
                "distance_recruiting_m": float(self.dist_recruit[i] * m),
                "time_flocking_s": float(time_flock[i]),
                "time_recruiting_s": float(time_recruit[i]),
            })  # fmt: skip
        attempts = self.ctrl.recruit_attempts
        docked_events = sum(1 for e in self.events if e.kind == "docked")
        # attempts - (modules to recruit) for a formed organism; for a time-out the attempts
        # that failed (the one still approaching is not redundant yet).
        needed = docked_events + len(self.ctrl.recruits)
        org_stats = {
            "name": self.org.name,
            "modules": len(self.org),
            "recruit_attempts": attempts,
            "successful_recruits": docked_events,
            "failed_recruits": attempts - docked_events,
            "redundant_recruits": attempts - needed,
            "time_flocking_s": float(np.round(time_flock.sum(), 6)),
            "time_recruiting_s": float(np.round(time_recruit.sum(), 6)),
            "total_time_s": float(round(t, 9)),
            "status": status,
        }
        trace = SimTrace(
            times=np.array(self._samples_t),
            poses=np.stack(self._samples_pose),
            states=np.stack(self._samples_state).astype(np.int64),
            state_names=list(STATE_NAMES),
            arena=(self.width, self.height),
            obstacles=list(self.world.obstacles),
            goal_cells=[self._lattice_pose(c, 0)[:2] for c in self.org.cells()],
            goal_headings=[heading_angle(mm.heading) for mm in self.org.modules],
            approach_paths=self.approach_paths,
            recruit_target=np.array(self._samples_target, dtype=float),
            events=list(self.events),
            series={k: np.array(v) for k, v in self._series.items()},
        )
        return DamResult(
            status=status, organism=self.org, config=cfg, seed=self.seed, robots=self.n,
            sim_time=float(round(t, 9)), wall_s=wall, trace=trace, robot_stats=robots,
            organism_stats=org_stats, final_cells=self.final_cells(),
            max_overlap=self.world.max_overlap(),
            inside_arena=bool(self.world.inside_arena().all()),
            seed_pose=self.seed_pose, source=self.source, kept=self.kept, reason=self.reason,
            faults=self.fault_spec,
            fault_counts=self.faults.counts() if self.faults is not None else None,
            docked_robots=tuple(int(i) for i in np.flatnonzero(self.world.docked())),
        )  # fmt: skip


def run_seed(rng: np.random.Generator) -> int:
    """The integer seed behind a run's Generator (the approach planner's OMPL seed)."""
    entropy = getattr(rng.bit_generator.seed_seq, "entropy", None)
    if isinstance(entropy, int):
        return entropy
    return int(rng.bit_generator.seed_seq.generate_state(1)[0])


def _default_planner(
    width: float, height: float, seed: int, obstacles: list[np.ndarray] | None = None
) -> Any:
    # Import what the planner loads lazily now: a first query that pays for the imports can
    # run into its wall-clock safety limit, and then the run depends on the machine's speed.
    import ompl.base
    import ompl.geometric  # noqa: F401
    import scipy.ndimage  # noqa: F401

    from shapec.sim.approach import ApproachPlanner

    return ApproachPlanner(width, height, seed=seed, static_obstacles=obstacles or ())


def _lattice_planner(
    width: float, height: float, seed: int, obstacles: list[np.ndarray] | None = None
) -> Any:
    from shapec.sim.lattice_approach import LatticePlanner

    return LatticePlanner(width, height, seed=seed, static_obstacles=obstacles or ())


def run_dam(
    org: Organism,
    cfg: DamConfig,
    seed: int = 0,
    *,
    source: Organism | None = None,
    grid: GridMap | None = None,
    progress: Callable[[float, int], None] | None = None,
    faults: FaultSpec | None = None,
) -> DamResult:
    """Form ``org`` with the DAM former (from ``source`` when reconfiguring, among the
    obstacles of ``grid`` when given, with ``faults`` injected)."""
    return Harness(org, cfg, seed, source=source, grid=grid, faults=faults).run(progress)


__all__ = ["RECRUITING", "DamResult", "Harness", "run_dam"]
