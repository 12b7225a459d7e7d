"""The DAM loop: one run's world, its rooms, and the control tick that drives them.

Like ARGoS' loop functions, the harness is the only part that owns the world
(``shapec.sim.world.World``); the controllers (``SwarmController``) see only their sensor frame
and their inbox. It builds the rooms once: the arena and start poses (``arena``), the start
organism (``seeding``), the sensors (``sensors``), the message channels (``channels``), the
docking latch (``docking``), the wheels (``wheels``) and the measurements (``metrics``); with
``faults`` each room that a fault touches is decorated once, so the loop never asks. Each
control tick: read the poses, build the sensor frames, deliver last tick's messages, run the
controllers, lock and release docking units, drive the wheels, step the physics, count and
sample. The run ends when the seed announces the organism complete (``formed``), when failed
robots leave it unfinishable (``infeasible``, with the reason) or at the time limit
(``timeout``).
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Callable
from typing import Any

import numpy as np

from shapec.compiler.ir import Organism
from shapec.errors import InfeasibleError
from shapec.formers.dam import compiled
from shapec.formers.dam.arena import Arena, Pose, layout, start_poses, swarm_size
from shapec.formers.dam.channels import channels_for
from shapec.formers.dam.config import DamConfig
from shapec.formers.dam.controller import RECRUITING, Actions, SwarmController
from shapec.formers.dam.docking import FaultyLatch, Latch, Links, docked_cells
from shapec.formers.dam.faults import Faults, FaultSpec
from shapec.formers.dam.group import Group, member_of
from shapec.formers.dam.holds import Holds, critical_path, recruit_holds
from shapec.formers.dam.metrics import DamResult, Metrics
from shapec.formers.dam.planners import planner_bank
from shapec.formers.dam.seeding import found, found_group
from shapec.formers.dam.sensors import FaultySensors, Sensors
from shapec.formers.dam.streams import Streams, run_rng
from shapec.formers.dam.wheels import FaultyWheels, Wheels
from shapec.lattice import SIDE_INDEX, Cell, wrap_array
from shapec.maps import GridMap
from shapec.sim import sensing
from shapec.sim.world import KERNEL_MIN, World
from shapec.trace import Event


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
        holds: Holds | None = None,
        group: Group | None = None,
    ) -> None:
        """``seed``: an int, or a Generator whose seed sequence names the run
        (``np.random.default_rng(s)`` runs exactly as ``s``); ``grid``: an obstacle map
        (MovingAI), stretched over the arena (else a random field when ``cfg.obstacle_density``
        > 0); ``faults``: what to inject; ``holds``: what parallel recruitment waits for
        (``shapec.formers.dam.holds``, parallel recruitment only; None: the compiler's schedule,
        ``recruit_holds``); ``group``: several organisms at once (``org`` is then the
        group's combined organism, ``shapec.formers.dam.group``; no source)."""
        rng, self.seed = run_rng(seed)
        self.group = group if group is not None and len(group) > 1 else None
        self.member_holds: list[Holds] = []
        self.member_cfgs: list[DamConfig] = []
        self.limits: list[float] = []  # each organism's own time limit (simulated s)
        if self.group is not None:
            org = self.group.combined
            cfg, self.member_cfgs, self.member_holds, self.limits = _group_config(self.group, cfg)
            holds = {}
        if cfg.recruit == "auto":
            cfg = dataclasses.replace(cfg, recruit=cfg.recruit_for(len(org)))
        if holds is None:
            holds = recruit_holds(org, cfg)
        self.holds: Holds = dict(holds) if cfg.recruit == "parallel" else {}
        if not cfg.timeout:
            cfg = dataclasses.replace(cfg, timeout=time_limit(org, cfg, self.holds))
        xs, ys = [c[0] for c in org.cells()], [c[1] for c in org.cells()]
        span = (max(xs) - min(xs) + 1, max(ys) - min(ys) + 1)
        cfg = dataclasses.replace(cfg, approach_timeout=cfg.approach_timeout_for(*span))
        self.org, self.cfg, self.source = org, cfg, source
        self.fault_spec = faults if faults is not None and faults.active else None
        n = group_size(cfg, self.group) if self.group is not None else swarm_size(cfg, org, source)
        need = max(len(org), len(source) if source else 0)
        if n < need:
            raise InfeasibleError(
                f"error: {n} robots cannot form {org.name!r} ({len(org)} modules"
                + (f", starting from {len(source)}" if source else "")
                + ")"
            )
        self.n = n
        compiled.prepare(n, cfg.timeout / cfg.control_period)  # the kernels, if repaid
        start_rng, stream_rng, fault_rng, field_rng = _children(rng)
        self.arena = arena = layout(cfg, n, _cells(org, source), grid, field_rng)
        self.width, self.height = arena.width, arena.height
        self.seed_pose = arena.seed_pose
        self.obstacles = arena.obstacles
        self.world = World(
            arena.width, arena.height, dt=cfg.dt, max_speed=cfg.max_speed,
            max_turn=cfg.max_turn, obstacles=arena.obstacles, body=cfg.body,
        )  # fmt: skip
        bank = planner_bank(
            cfg, arena.width, arena.height, self.seed, arena.obstacles, planner_factory,
            # The compiled lattice query: in big swarms, or where the process has the kernels.
            compiled=n > KERNEL_MIN or compiled.kernels_loaded(),
        )
        self.ctrl = SwarmController(n, cfg, Streams(stream_rng, n), bank)
        self.links = Links(n)
        seeds = [m.offset for m in self.group.members] if self.group is not None else [(0, 0)]
        self.n_fixed = n_fixed = len(source) if source else len(seeds)
        self._place_robots(_start_poses(arena, cfg, n, org, source, start_rng, seeds))
        self.faults = (
            Faults(self.fault_spec, n, fault_rng, list(range(n_fixed, n)))
            if self.fault_spec is not None
            else None
        )
        self.events: list[Event] = []
        self.sensors = Sensors(cfg, self.world)
        self.latch = Latch(self.world, self.links, arena, self.events)
        self.wheels = Wheels(self.world)
        if self.faults is not None:
            self.sensors = FaultySensors(self.sensors, self.faults)
            self.latch = FaultyLatch(self.world, self.links, arena, self.events, self.faults)
            self.wheels = FaultyWheels(self.world, self.faults, org, cfg, arena)
        self.channels = channels_for(cfg, self.faults, n)
        self.reason = ""
        self.formed_at: dict[int, float] = {}  # seed robot -> when its organism was complete
        # organism -> (its own limit's time, its modules docked then): not formed by it
        self.expired: dict[int, tuple[float, int]] = {}
        if self.group is not None:
            self.links.organism[: len(seeds)] = np.arange(len(seeds))
            self.channels.bus.wiring = self.links.organism  # one bus per organism
            members = [dataclasses.replace(c, approach_timeout=cfg.approach_timeout)
                       for c in self.member_cfgs]  # fmt: skip
            owners: list[int] = []
            fx = found_group(self.ctrl, self.group, members, arena, self.member_holds, owners)
            self.kept = 0
        else:
            fx, self.kept = found(self.ctrl, org, source, cfg, arena, self.holds)
            owners = [0] * len(fx.events)
        self.channels.post(fx.swarm, fx.bus)
        for (kind, text, level), k in zip(fx.events, owners, strict=True):
            self.events.append(Event(0.0, kind, text, k, level,
                                     k if self.group is not None else None))  # fmt: skip
        self.ctrl.watch = bool(self.faults is not None and self.fault_spec.drop)
        if self.ctrl.watch:  # self-repair: the bus runs through the docking units
            self.channels.bus.wiring = self.links.organism
        # Self-repair: the target's leaves (a module without children may drop only there)
        self._leaf_cells = {m.cell for m in org.modules if not org.children[m.id]}
        samples = math.ceil(cfg.timeout / cfg.sample_period) + 2
        self.metrics = Metrics(n, self.world, self.ctrl, samples)
        self._bumped = np.zeros(n, dtype=bool)

    def _place_robots(self, poses: list[Pose]) -> None:
        """Robots 0..N-1 at their start poses; the start organism's (the first) docked there."""
        self.world.add_robots(poses)
        for k in range(self.n_fixed):
            self.world.dock(k, *poses[k])
        if self.source:
            for m in self.source.modules[1:]:
                assert m.parent is not None and m.side is not None
                self.links.link(m.parent, SIDE_INDEX[m.side], m.id)

    # ------------------------------------------------------------------ the loop
    def run(
        self, progress: Callable[[float, int], None] | None = None, deadline: float | None = None
    ) -> DamResult:
        """Run to formation or the time limit; ``progress(sim_time, modules)`` now and then.

        ``deadline`` (a ``time.perf_counter()`` value) stops the run early as a ``timeout``
        whose reason says so: the wall-clock budget of a caller (a sweep's run limit)."""
        cfg = self.cfg
        wall0 = time.perf_counter()
        substeps = round(cfg.control_period / cfg.dt)
        max_ticks = math.ceil(cfg.timeout / cfg.control_period - 1e-9)
        sample_every = max(1, round(cfg.sample_period / cfg.control_period))
        status = "timeout"
        tick = 0
        t = 0.0
        self.metrics.sample(0.0)
        for tick in range(max_ticks):
            t = round(tick * cfg.control_period, 9)
            if self.group is None:
                self._tick(t, tick, substeps)
            else:  # several organisms: each event names the organism it concerns
                first, before = len(self.events), self._recruiters()
                self._tick(t, tick, substeps)
                self._name_organisms(first, before)
            t_end = round((tick + 1) * cfg.control_period, 9)
            if (tick + 1) % sample_every == 0:
                self.metrics.sample(t_end)
            if progress is not None and tick % 50 == 0:
                progress(t_end, int(self.world.docked().sum()))
            if self.group is not None:
                for s in self.ctrl.finished - self.formed_at.keys():
                    self.formed_at[s] = t_end
                self._expire(t_end)
                if self._settled():  # each organism formed or past its own limit
                    status = "timeout"
                    self.reason = self._expired_reason()
                    t = t_end
                    break
            if self.ctrl.formed and self._whole():
                status = "formed"
                t = t_end
                break
            self.reason = self.wheels.stranded()
            if self.reason:
                status = "infeasible"
                t = t_end
                break
            if deadline is not None and tick % 10 == 0 and time.perf_counter() >= deadline:
                self.reason = f"the wall-clock deadline came at {t_end:.1f} s simulated"
                t = t_end
                break
        else:
            t = max_ticks * cfg.control_period
        if not self.metrics.times or self.metrics.times[-1] < t - 1e-9:
            self.metrics.sample(t)
        kind = {"formed": "finished"}.get(status, status)
        why = f": {self.reason}" if self.reason else ""
        self.events.append(Event(t, kind, f"run {status} at {t:.1f} s{why}", None,
                                 "INFO" if status == "formed" else "WARN"))  # fmt: skip
        if progress is not None:
            progress(t, int(self.world.docked().sum()))
        result = self.metrics.result(
            status, t, time.perf_counter() - wall0, org=self.org, cfg=cfg, seed=self.seed,
            arena=self.arena, events=self.events, source=self.source, kept=self.kept,
            reason=self.reason, faults=self.fault_spec,
            fault_counts=self.faults.counts() if self.faults is not None else None,
        )  # fmt: skip
        if self.ctrl.watch:
            repairs = tuple(r for b in self.ctrl.modules.values() if b.is_seed for r in b.repairs)
            left = self.ctrl.repair_left
            result = dataclasses.replace(
                result, repairs=repairs,
                repair_left=(left["cut_off"], left["blocking"]),
            )  # fmt: skip
        if self.group is None:
            return result
        return dataclasses.replace(result, organisms=self._organisms(result))

    def _expire(self, t: float) -> None:
        """Note each organism not formed by its own limit, with its modules docked then: as
        alone, it timed out there (the run goes on for the organisms with longer limits)."""
        assert self.group is not None
        for k, limit in enumerate(self.limits):
            if k in self.formed_at or k in self.expired or t < limit - 1e-9:
                continue
            cells = self.final_cells()
            self.expired[k] = (t, sum(1 for c in cells if member_of(self.group, c) == k))
            name = self.group.members[k].organism.name
            self.events.append(Event(t, "timeout", f"{name} not formed within its own limit "
                                     f"({limit:.0f} s)", k, "WARN", k))  # fmt: skip

    def _settled(self) -> bool:
        """Some organism timed out and every other one is formed or timed out too."""
        return bool(self.expired) and len(self.expired.keys() | self.formed_at.keys()) == len(
            self.limits
        )

    def _expired_reason(self) -> str:
        assert self.group is not None
        names = ", ".join(self.group.members[k].organism.name for k in sorted(self.expired))
        return f"not formed within its own time limit: {names}"

    def _organisms(self, result: DamResult) -> tuple[dict[str, Any], ...]:
        """One entry per organism of the group: name, status, when formed, modules docked
        (the world's docked cells in its goal), recruits (its dockings) and their attempts."""
        assert self.group is not None
        docked = [0] * len(self.group)
        for cell in result.final_cells:
            k = member_of(self.group, cell)
            if k is not None:
                docked[k] += 1
        recruits = [0] * len(self.group)
        attempts = [0] * len(self.group)
        wiring = self.links.organism
        for e in self.events:
            if e.kind == "docked" and e.robot is not None and wiring[e.robot] >= 0:
                recruits[int(wiring[e.robot])] += 1
        for brain in self.ctrl.modules.values():
            if wiring[brain.robot] >= 0:
                attempts[int(wiring[brain.robot])] += brain.attempts
        out = []
        for k, member in enumerate(self.group.members):
            done = k in self.formed_at and k not in self.expired
            late = self.expired.get(k)  # timed out at its own limit: its figures then
            status = "formed" if done else "timeout" if late else result.status
            out.append({
                "name": member.organism.name, "status": status,
                "time_formed_s": self.formed_at[k] if done else None,
                "modules": len(member.organism),
                "modules_docked": late[1] if late else docked[k], "recruits": recruits[k],
                "recruit_attempts": attempts[k], "seed_cell": list(member.offset),
                "recruit": self.member_cfgs[k].recruit, "time_limit_s": self.limits[k],
            })  # fmt: skip
        return tuple(out)

    def _recruiters(self) -> dict[int, int]:
        """Several organisms: the organism each robot belongs to now, a recruit its
        recruiter's (a recruit that gives up in a tick is still named by it)."""
        wiring = self.links.organism
        out = {r: int(wiring[b.beacon.recruiter]) for r, b in self.ctrl.recruits.items()
               if wiring[b.beacon.recruiter] >= 0}  # fmt: skip
        out.update((int(i), int(wiring[i])) for i in np.flatnonzero(wiring >= 0))
        return out

    def _name_organisms(self, first: int, before: dict[int, int]) -> None:
        """Events from ``first`` on get the organism of their robot (after the tick, else as
        it was before it)."""
        now = self._recruiters()
        for k in range(first, len(self.events)):
            e = self.events[k]
            if e.robot is not None and e.organism is None:
                org = now.get(e.robot, before.get(e.robot))
                if org is not None:
                    self.events[k] = dataclasses.replace(e, organism=org)

    def _whole(self) -> bool:
        """Every drop fault done, no repair under way and every vacancy a seed heard of
        filled, every cell lost or taken off grown again (self-repair)."""
        if not self.ctrl.watch or self.faults is None:
            return True
        # A repair session opens in the tick of the drop, the seed hears of it a tick later.
        brains = self.ctrl.modules.values()
        return not self.faults.drop_at and not any(
            b.vacancies or b.regrow or b.regrow_sides or any(s.repair for s in b.sessions.values())
            for b in brains
        )

    def _drop_due(self, t: float) -> None:
        """Fault: the next due drop takes a docked module (not the seed) whose subtree is
        built and quiet off the organism; with none yet it waits for one. The modules below
        it lose their bus link to the seed (the bus runs through the docking units)."""
        faults = self.faults
        if faults is None or not faults.drop_at or t < faults.drop_at[0]:
            return
        poses = self.world.poses()
        quiet = self._quiet()
        ready = [i for i in sorted(self.ctrl.modules) if quiet.get(i) and self._droppable(i, poses)]
        if not ready:
            return
        robot = self._victim(ready)
        faults.drop_at.pop(0)
        faults.dropped.append((t, robot))
        self._cut_bus(robot)
        self.latch.release(robot)
        act = Actions(v=np.zeros(0), w=np.zeros(0))
        self.ctrl.drop(robot, t, float(poses[robot, 0]), float(poses[robot, 1]), act)
        self.events += [Event(t, kind, text, r, level) for r, kind, text, level in act.events]

    def _victim(self, ready: list[int]) -> int:
        """Which of the ``ready`` modules drops (the fault's own stream)."""
        assert self.faults is not None
        return ready[int(self.faults.drop_rng.integers(len(ready)))]

    def _quiet(self) -> dict[int, bool]:
        """For each member: is its subtree (itself included) quiet, with no recruitment,
        token, repair or leaving in it? One pass up from the leaves."""
        ctrl = self.ctrl
        quiet: dict[int, bool] = {}
        for root in [i for i, b in ctrl.modules.items() if b.is_seed]:
            stack: list[tuple[int, bool]] = [(root, False)]
            while stack:
                r, done = stack.pop()
                m = ctrl.modules.get(r)
                if m is None:
                    quiet[r] = False
                    continue
                if not done:
                    stack.append((r, True))
                    stack.extend((c, False) for c in m.children.values())
                    continue
                busy = (r in ctrl.leavers or m.leaving or bool(m.sessions) or m.has_token
                        or m.waiting_child is not None or bool(m.open_children)
                        or bool(m.regrow_sides))  # fmt: skip
                quiet[r] = not busy and all(quiet.get(c, False) for c in m.children.values())
        return quiet

    def _droppable(self, i: int, poses: np.ndarray) -> bool:
        """Module ``i`` (its subtree quiet) may drop: not a seed, on its parent's unit, and
        its subtree built: a module without children must be a target leaf (else its
        children are still to come)."""
        b = self.ctrl.modules[i]
        if b.is_seed or not self.links.locked[i, 0]:
            return False
        if b.children:
            return b.complete
        sx, sy, _ = self.arena.seed_pose
        return (round(poses[i, 0] - sx), round(poses[i, 1] - sy)) in self._leaf_cells

    def _cut_bus(self, robot: int) -> None:
        """The modules wired to ``robot``'s sides other than its front form buses of their
        own once it is gone: each such subtree gets its own wiring label."""
        links, n = self.links, self.n
        for side in (1, 2, 3):
            other = links.links.get((robot, side))
            if other is None:
                continue
            label = n + other[0]
            stack, seen = [other[0]], {robot, other[0]}
            while stack:
                r = stack.pop()
                links.organism[r] = label
                for s in range(4):
                    nb = links.links.get((r, s))
                    if nb is not None and nb[0] not in seen:
                        seen.add(nb[0])
                        stack.append(nb[0])

    def _tick(self, t: float, tick: int, substeps: int) -> None:
        self.events.extend(self.wheels.update(t))
        if self.ctrl.watch:
            self._drop_due(t)
        poses = self.world.poses()
        near = sensing.Neighbourhood(poses[:, :2])  # one k-d tree a tick, built if needed
        sensors = self.sensors.frame(poses, self._bumped, self.links.locked, near)
        s_in, b_in = self.channels.deliver(poses, self.world.docked(), near)
        act = self.ctrl.step(t, tick, sensors, s_in, b_in)
        self.channels.post(act.swarm, act.bus)
        for robot, kind, text, level in act.events:
            self.events.append(Event(t, kind, text, robot, level))
        for robot, path in act.planned:
            self.metrics.approach_paths.append((t, robot, path))
        for robot, recruiter, side, cell, heading in act.locks:
            self.latch.lock(t, robot, recruiter, side, cell, heading)
        for robot in act.unlocks:
            self.latch.release(robot)
        self.metrics.count_states()
        self.wheels.drive(act.v, act.w)
        for _ in range(substeps):
            self.world.step()
        # Contacts persist while bodies touch: the last substep's bumps stand for the tick.
        self._bumped = self.world.bumped()
        self.metrics.count_distance()

    def final_cells(self) -> list[Cell]:
        """Lattice cells (relative to the seed) of every docked robot."""
        return docked_cells(self.world, self.arena)


def _group_config(
    group: Group, cfg: DamConfig
) -> tuple[DamConfig, list[DamConfig], list[Holds], list[float]]:
    """A group's run config, and each organism's own as it would be alone: its config (its
    recruitment, ``auto`` resolved by its own size: its brains recruit that way), its holds
    (in the run's frame) and its time limit. The run's config recruits as the largest
    organism (what the run reports) and runs to the longest limit."""
    members = [dataclasses.replace(cfg, recruit=cfg.recruit_for(len(m.organism)))
               for m in group.members]  # fmt: skip
    holds = [m.shift_holds(recruit_holds(m.organism, c)) if c.recruit == "parallel" else {}
             for m, c in zip(group.members, members, strict=True)]  # fmt: skip
    limits = [c.timeout or time_limit(m.organism, c, recruit_holds(m.organism, c))
              for m, c in zip(group.members, members, strict=True)]  # fmt: skip
    largest = max(range(len(members)), key=lambda k: len(group.members[k].organism))
    run = dataclasses.replace(cfg, recruit=members[largest].recruit, timeout=max(limits))
    return run, members, holds, limits


def group_size(cfg: DamConfig, group: Group) -> int:
    """A group's swarm: ``cfg.robots``, else the sum of each organism's own swarm."""
    return cfg.robots or sum(swarm_size(cfg, m.organism) for m in group.members)


def time_limit(org: Organism, cfg: DamConfig, holds: Holds) -> float:
    """The run's simulated time limit when ``cfg.timeout`` is 0 (``DamConfig.timeout_for``):
    by the organism's size and its critical path, the dockings that must follow one another.
    Sequential recruitment docks one module at a time: every docking is on its path."""
    sequential = cfg.recruit_for(len(org)) == "sequential"
    return cfg.timeout_for(len(org), len(org) - 1 if sequential else critical_path(org, holds))


def start_layout(
    org: Organism,
    cfg: DamConfig,
    seed: int | np.random.Generator = 0,
    *,
    source: Organism | None = None,
    grid: GridMap | None = None,
) -> tuple[Arena, np.ndarray]:
    """The arena of the run ``Harness(org, cfg, seed, ...)`` and its robots' start poses,
    (N, 3) x, y, phi in [-pi, pi) exactly as the world reports them before the first step,
    without building the world or the controllers."""
    rng, _ = run_rng(seed)
    start_rng, _, _, field_rng = _children(rng)
    n = swarm_size(cfg, org, source)
    arena = layout(cfg, n, _cells(org, source), grid, field_rng)
    poses = np.array(_start_poses(arena, cfg, n, org, source, start_rng, [(0, 0)]), dtype=float)
    poses[:, 2] = wrap_array(poses[:, 2])
    return arena, poses


def _children(rng: np.random.Generator) -> list[np.random.Generator]:
    """The run's streams: start poses, robots, faults, obstacle field (the last two spawned
    later, so that runs without them kept their numbers)."""
    start_rng, stream_rng = rng.spawn(2)
    fault_rng, field_rng = rng.spawn(2)
    return [start_rng, stream_rng, fault_rng, field_rng]


def _cells(org: Organism, source: Organism | None) -> list[Cell]:
    """Every cell the target or the source organism occupies (what the arena keeps free)."""
    return list(org.cells()) + (list(source.cells()) if source else [])


def _start_poses(
    arena: Arena,
    cfg: DamConfig,
    n: int,
    org: Organism,
    source: Organism | None,
    rng: np.random.Generator,
    seeds: list[Cell],
) -> list[Pose]:
    """Robots 0..N-1: the start organism's modules (the seeds alone at their ``seeds`` cells,
    or the source organism) at their lattice poses, then the free robots at their start
    poses."""
    if source is not None:
        fixed = [arena.lattice_pose(m.cell, m.heading) for m in source.modules]
    else:
        fixed = [arena.lattice_pose(cell, 0) for cell in seeds]
    return fixed + start_poses(arena, cfg, n - len(fixed), _cells(org, source), rng)


def run_dam(
    org: Organism,
    cfg: DamConfig,
    seed: int | np.random.Generator = 0,
    *,
    source: Organism | None = None,
    grid: GridMap | None = None,
    progress: Callable[[float, int], None] | None = None,
    faults: FaultSpec | None = None,
    holds: Holds | None = None,
) -> DamResult:
    """Form ``org`` with the DAM former (from ``source`` when reconfiguring, among the
    obstacles of ``grid`` when given, with ``faults`` injected, parallel recruitment waiting
    for ``holds``, by default the compiler's schedule)."""
    harness = Harness(org, cfg, seed, source=source, grid=grid, faults=faults, holds=holds)
    return harness.run(progress)


def drop_at(cell: tuple[int, int]) -> type[Harness]:
    """A harness class whose drops take only the module at ``cell`` (relative to the seed), once
    the organism stood: a chosen knock-out for experiments (benchmarks/dam_repair.py --closed)
    and tests, where a random drop would rarely hit the module of interest."""

    class DropAt(Harness):
        def _droppable(self, i: int, poses: np.ndarray) -> bool:
            sx, sy, _ = self.arena.seed_pose
            at = (round(poses[i, 0] - sx), round(poses[i, 1] - sy))
            return self.ctrl.formed and at == cell and super()._droppable(i, poses)

    return DropAt


__all__ = ["RECRUITING", "DamResult", "Harness", "drop_at", "run_dam", "start_layout"]
