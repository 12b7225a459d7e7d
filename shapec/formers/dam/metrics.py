"""What a DAM run measures, and the finished run: sampling, statistics, ``DamResult``.

``Metrics`` counts each robot's control ticks and path length in Flocking and in recruiting
(LocateBeacon, Alignment, Docking), samples the trace (poses, states, the engaged recruiter's
approach goal, the state counts, docked modules and recruit attempts) every ``sample_period``,
keeps the planned approach paths, and assembles the ``DamResult``: the thesis' per-robot and
per-organism statistics, the ``SimTrace`` and what the validator reads. Membership of the
organism in the statistics (organism ids, module states, redundant recruits) is read from the
world's docked robots, the state the validator checks, not from the controllers' beliefs.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from shapec.compiler.ir import Organism
from shapec.formers.dam import kernels
from shapec.formers.dam.arena import Arena
from shapec.formers.dam.blocked import Undocked, undocked
from shapec.formers.dam.config import DamConfig
from shapec.formers.dam.controller import (
    DISASSEMBLY,
    DOCKING,
    FLOCKING,
    IN_ORGANISM,
    LOCATE_BEACON,
    RECRUITMENT,
    STATE_NAMES,
    SwarmController,
)
from shapec.formers.dam.docking import docked_cells
from shapec.formers.dam.faults import FaultSpec
from shapec.lattice import Cell, heading_angle
from shapec.sim import sensing
from shapec.sim.compiled import loaded as kernels_loaded
from shapec.sim.world import World
from shapec.trace import Event, SimTrace

#: Which states count as row 0 (Flocking) and row 1 (recruiting: LocateBeacon, Alignment,
#: Docking) of the per-state ticks and distances, by state number.
_COUNTED = np.zeros((2, len(STATE_NAMES)), dtype=bool)
_COUNTED[0, FLOCKING] = True
_COUNTED[1, LOCATE_BEACON : DOCKING + 1] = True
#: Above this many robots the counts run as compiled loops (numba is loaded by then), and below
#: too in a process that has loaded the kernels (``shapec.sim.compiled``).
KERNEL_ABOVE = sensing.PAIRWISE_MAX

#: Controller states of a robot that is part of the organism.
MODULE_STATES = frozenset({RECRUITMENT, IN_ORGANISM, DISASSEMBLY})


def _state(state: int, docked: bool) -> str:
    """A robot's state in the statistics: a robot the world has docked is InOrganism until
    its controller says which module state it is in."""
    if docked and state not in MODULE_STATES:
        state = IN_ORGANISM
    return STATE_NAMES[state]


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
    #: not formed: each module never docked and what blocked it (shapec.formers.dam.blocked)
    undocked: tuple[Undocked, ...] = ()
    #: several organisms (``shapec.formers.dam.group``): one entry each, in the given order
    organisms: tuple[dict[str, Any], ...] = ()
    #: self-repair (drop faults): how long each filled vacancy stood open [s]
    repairs: tuple[float, ...] | None = None
    #: self-repair: modules that left by Disassembly for a repair (cut off below a dropped
    #: module, taken off as a blocking part)
    repair_left: tuple[int, int] | None = None

    @property
    def recruit_attempts(self) -> int:
        return int(self.organism_stats["recruit_attempts"])


class Rows:
    """Rows of one shape appended one at a time into one array set aside for ``capacity``
    of them (``np.empty``: the system commits the pages only as rows fill them), doubled if
    ever full. ``array()`` is a view of the rows so far: a run's trace takes its samples'
    memory once, not a list of rows and then a stacked copy."""

    def __init__(self, capacity: int, shape: tuple[int, ...], dtype: type) -> None:
        self._buf = np.empty((max(1, capacity), *shape), dtype=dtype)
        self.count = 0

    def append(self, row: np.ndarray) -> None:
        if self.count == len(self._buf):
            grown = np.empty((2 * len(self._buf), *self._buf.shape[1:]), self._buf.dtype)
            grown[: self.count] = self._buf
            self._buf = grown
        self._buf[self.count] = row
        self.count += 1

    def array(self) -> np.ndarray:
        return self._buf[: self.count]


class Metrics:
    """One run's statistics and trace samples, read from the world and the controllers."""

    def __init__(self, n: int, world: World, ctrl: SwarmController, samples: int = 64) -> None:
        """``samples``: how many trace samples the run takes at most (their arrays are set
        aside once, and grow if a run ever takes more)."""
        self.world, self.ctrl = world, ctrl
        # Row 0 Flocking, row 1 recruiting: control ticks (exact) and path length, each
        # state's counts one numpy operation (or one compiled loop for a large swarm).
        self._ticks = np.zeros((2, n), dtype=np.int64)
        self._dist = np.zeros((2, n))
        self.ticks_flock, self.ticks_recruit = self._ticks
        self.dist_flock, self.dist_recruit = self._dist
        self._in = np.zeros((2, n), dtype=bool)  # this tick's states (count_states)
        self._compiled = n > KERNEL_ABOVE or kernels_loaded()
        if self._compiled:
            kernels.load()  # in the setup, not in the first tick
        self._last_dist = world.distance_travelled()
        self.times: list[float] = []
        # float32: the recording keeps float32 anyway, and a long run of thousands of robots
        # takes half the memory (the statistics come from the world, in float64).
        self._poses = Rows(samples, (n, 3), np.float32)
        self._states = Rows(samples, (n,), np.int8)
        self._targets: list[tuple[float, float]] = []
        self.series: dict[str, list[float]] = {"modules_docked": [], "recruit_attempts": []}
        for name in STATE_NAMES:
            self.series[f"state/{name}"] = []
        self._state_series = [self.series[f"state/{name}"] for name in STATE_NAMES]
        self.approach_paths: list[tuple[float, int, np.ndarray]] = []

    def count_states(self) -> None:
        """Before the physics steps: one control tick in each robot's current state."""
        st = self.ctrl.state
        if self._compiled:
            kernels.count_states(st, self._in, self._ticks)
            return
        self._in = _COUNTED.take(st, axis=1)
        self._ticks += self._in

    def count_distance(self) -> None:
        """After the physics steps: the tick's path length goes to the state it was driven in
        (``inc * in_state``: the same products and sums for every robot, whatever its
        state)."""
        dist = self.world.distance_travelled()
        if self._compiled:
            kernels.count_distance(dist, self._last_dist, self._in, self._dist)
            return
        inc = dist - self._last_dist
        self._last_dist = dist
        self._dist += inc * self._in

    def sample(self, t: float) -> None:
        """One trace sample at sim time ``t``."""
        self.times.append(t)
        self._poses.append(self.world.pose_view())
        states = self.ctrl.state
        self._states.append(states)
        target = (math.nan, math.nan)
        for brain in self.ctrl.recruiting_modules():
            goal = brain.beacon_target()
            if goal is not None:
                target = goal
                break
        self._targets.append(target)
        if self._compiled:
            counts = kernels.state_counts(states, len(STATE_NAMES)).tolist()
        else:
            counts = np.bincount(states, minlength=len(STATE_NAMES)).tolist()
        for series, count in zip(self._state_series, counts, strict=False):
            series.append(float(count))
        self.series["modules_docked"].append(float(self.world.docked_count()))
        self.series["recruit_attempts"].append(float(self.ctrl.recruit_attempts))

    def result(
        self,
        status: str,
        t: float,
        wall: float,
        *,
        org: Organism,
        cfg: DamConfig,
        seed: int,
        arena: Arena,
        events: list[Event],
        source: Organism | None,
        kept: int,
        reason: str,
        faults: FaultSpec | None,
        fault_counts: dict[str, Any] | None,
    ) -> DamResult:
        """The finished run, ended with ``status`` at sim time ``t`` after ``wall`` seconds."""
        world, ctrl = self.world, self.ctrl
        n = world.n
        poses = world.poses()
        dist = world.distance_travelled()
        m = cfg.robot_size_m
        # Who is in the organism comes from the world, as the validator reads it: a robot the
        # world has docked on its cell is that cell's module even if its controller has not
        # yet heard (a lost bus message); one the world has not docked is in no organism.
        docked = world.docked()
        sx, sy, _ = arena.seed_pose
        module_at = {mm.cell: mm.id for mm in org.modules}
        beliefs = {b.robot: b.org_id for b in ctrl.modules.values()}
        org_ids: dict[int, int] = {}
        for i in np.flatnonzero(docked):
            cell = (round(poses[i, 0] - sx), round(poses[i, 1] - sy))
            org_ids[int(i)] = module_at.get(cell, beliefs.get(int(i), -1))
        time_flock = np.round(self.ticks_flock * cfg.control_period, 9)
        time_recruit = np.round(self.ticks_recruit * cfg.control_period, 9)
        robots = []
        for i in range(n):
            robots.append({
                "id": i,
                "x": float(poses[i, 0]),
                "y": float(poses[i, 1]),
                "angle_deg": float(math.degrees(poses[i, 2])),
                "organism_id": org_ids.get(i, -1),
                "state": _state(int(ctrl.state[i]), bool(docked[i])),
                "distance_m": float(dist[i] * m),
                "distance_flocking_m": float(self.dist_flock[i] * m),
                "distance_recruiting_m": float(self.dist_recruit[i] * m),
                "time_flocking_s": float(time_flock[i]),
                "time_recruiting_s": float(time_recruit[i]),
            })  # fmt: skip
        attempts = ctrl.recruit_attempts
        docked_events = sum(1 for e in events if e.kind == "docked")
        # attempts - (modules to recruit) for a formed organism; for a time-out the attempts
        # that failed (the one still approaching is not redundant yet).
        needed = docked_events + len(set(ctrl.recruits) - set(org_ids))
        org_stats = {
            "name": org.name,
            "modules": len(org),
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
            times=np.array(self.times),
            poses=self._poses.array(),
            states=self._states.array(),  # int8: 9 states, a byte a robot a sample
            state_names=list(STATE_NAMES),
            arena=(arena.width, arena.height),
            obstacles=list(world.obstacles),
            goal_cells=[arena.lattice_pose(c, 0)[:2] for c in org.cells()],
            goal_headings=[heading_angle(mm.heading) for mm in org.modules],
            approach_paths=self.approach_paths,
            recruit_target=np.array(self._targets, dtype=float),
            events=list(events),
            series={k: np.array(v) for k, v in self.series.items()},
        )
        cells = docked_cells(world, arena)
        missing: tuple[Undocked, ...] = ()
        if status != "formed":
            missing = tuple(undocked(org, cells, list(ctrl.modules.values()), ctrl.give_ups, t))
        return DamResult(
            status=status, organism=org, config=cfg, seed=seed, robots=n,
            sim_time=float(round(t, 9)), wall_s=wall, trace=trace, robot_stats=robots,
            organism_stats=org_stats, final_cells=cells,
            max_overlap=world.max_overlap(), inside_arena=bool(world.inside_arena().all()),
            seed_pose=arena.seed_pose, source=source, kept=kept, reason=reason,
            faults=faults, fault_counts=fault_counts,
            docked_robots=tuple(int(i) for i in np.flatnonzero(world.docked())),
            undocked=missing,
        )  # fmt: skip
