"""The robots' controllers: each robot's own DAM finite state machine (thesis Figs. 2.3, 3.2).

States: Flocking, LocateBeacon, Alignment, Docking, Recruitment, InOrganism, Disassembly,
Recover. Row i of every array here is robot i's controller; a controller reads only its own
sensor row (``SensorFrame``), the messages delivered to it, and its own random stream, never the
world. The common states (Flocking, Recover, InOrganism) are evaluated over all their robots at
once with numpy, or a compiled loop for a large swarm (each row from that robot's inputs
only); the rare ones run per robot:
``RecruitBrain`` (LocateBeacon, Alignment, Docking), ``ModuleBrain`` (Recruitment, InOrganism
bookkeeping) and the Disassembly drive.

Transitions:
  Flocking --beacon heard--> (answers MSG-Candidate) --invited--> LocateBeacon (MSG-InRange)
  Flocking --robot/wall ahead within the reaction distance, or a bump, or MSG-Expelling--> Recover
  Recover --front clear (after recover_min) or recover_max--> Flocking
  LocateBeacon --close to the goal--> Alignment (emits MSG-Expelling) --on the goal--> Docking
  LocateBeacon/Alignment --collision / no path / time-out--> Recover (MSG-Restart to the recruiter)
  Docking --in position: MSG-DockingReady; the recruiter locks--> InOrganism (welcome)
  InOrganism --token or branch with sides to recruit--> Recruitment --all sides done--> InOrganism
  InOrganism --told to leave, at most one docked neighbour--> Disassembly --clear,
  MSG-UnDocked--> Flocking

The controller's jobs live in one module each, mixed into ``SwarmController``, which holds
their common arrays: ``shapec.formers.dam.flocking`` (Flocking, Recover), ``free_robots``
(answering beacons, becoming recruits), ``recruiting`` (the recruits), ``members`` (the
members' messages and ticks, Disassembly) and ``organism`` (joining, seeding, member states);
the states and the per-tick inputs and outputs are in ``shapec.formers.dam.fsm``.
"""

from __future__ import annotations

from collections import Counter

import numpy as np

from shapec.formers.dam import kernels
from shapec.formers.dam.beacon_fix import BeaconFix
from shapec.formers.dam.brain import ModuleBrain
from shapec.formers.dam.config import DamConfig
from shapec.formers.dam.flocking import KERNEL_ABOVE, Flocking
from shapec.formers.dam.free_robots import FreeRobots
from shapec.formers.dam.fsm import (
    ALIGNMENT,
    DISASSEMBLY,
    DOCKING,
    FAILED,
    FLOCKING,
    IN_ORGANISM,
    LOCATE_BEACON,
    RECOVER,
    RECRUITING,
    RECRUITMENT,
    STATE_NAMES,
    Actions,
    Leaver,
    SensorFrame,
    State,
)
from shapec.formers.dam.homing import Homing
from shapec.formers.dam.member_map import Feed
from shapec.formers.dam.members import Members
from shapec.formers.dam.messages import BusMessage, SwarmMessage
from shapec.formers.dam.organism import Organism
from shapec.formers.dam.planners import PlannerBank, RobotPlanner
from shapec.formers.dam.recruit import RecruitBrain
from shapec.formers.dam.recruiting import Recruiting
from shapec.formers.dam.streams import Streams
from shapec.lattice import Cell

__all__ = [
    "ALIGNMENT", "DISASSEMBLY", "DOCKING", "FAILED", "FLOCKING", "IN_ORGANISM", "LOCATE_BEACON",
    "RECOVER", "RECRUITING", "RECRUITMENT", "STATE_NAMES",
    "Actions", "Leaver", "SensorFrame", "State", "SwarmController",
]  # fmt: skip


class SwarmController(Flocking, FreeRobots, Recruiting, Members, Organism, Homing):
    """The N robots' controllers, their common states vectorised."""

    def __init__(
        self, n: int, cfg: DamConfig, streams: Streams, bank: PlannerBank | None = None
    ) -> None:
        self.n, self.cfg, self.streams, self.bank = n, cfg, streams, bank
        if n > KERNEL_ABOVE:
            kernels.load()  # Flocking and Recover's kernel: numba's start-up in the setup
        # Each robot's own planning state (shapec.formers.dam.planners), made when it is first
        # recruited, and with a sensed map the static obstacles each robot has sensed so far.
        self.robot_planners: dict[int, RobotPlanner] = {}
        self.seen_obstacles: np.ndarray | None = None
        # What the recruits did, summed when each recruitment ends (benchmarks, statistics).
        self.recruit_totals: Counter[str] = Counter()
        self.state = np.full(n, State.FLOCKING, dtype=np.int8)
        self.turn = np.zeros(n)
        self.recover_dir = np.ones(n)
        self.recover_t0 = np.zeros(n)
        self.by_wall = np.zeros(n, dtype=bool)  # this Recover turns away from a wall
        self.follow_until = np.full(n, -1.0)  # Flocking follows the wall until then
        self.follow_side = np.ones(n)  # +1: the wall is on the left, -1: on the right
        self.grace_until = np.full(n, -1.0)
        self.reverse_until = np.full(n, -1.0)  # Recover backs straight out first until then
        self.recruits: dict[int, RecruitBrain] = {}
        self.modules: dict[int, ModuleBrain] = {}
        # The members with recruitment sessions or leaving: the only ones a tick runs. Every
        # call into a member's brain ends in _module_state, which keeps this set.
        self._busy: set[int] = set()
        self.leavers: dict[int, Leaver] = {}
        # Bus frames that reached a robot docked in the world before its WELCOME made it a
        # member (another module's JOINED in the same tick): read once the brain exists.
        self.early_bus: dict[int, list[BusMessage]] = {}
        # The organism bus's JOINED notices, once for all the members' maps that follow it,
        # and which robots' maps do (``members._members_bus``)
        self.feed = Feed()
        self.fed = np.zeros(n, dtype=bool)
        self.formed = False
        # Several organisms (shapec.formers.dam.group): the run is formed when every seed has
        # announced its organism complete; ``finished`` holds the seeds that have.
        self.organisms = 1
        self.finished: set[int] = set()
        self.watch = False  # self-repair: members watch their docking units (drop faults)
        self.no_units: set[int] = set()  # robots whose docking units failed: never recruited
        # Modules that left for a repair, by why: cut off from the seed, or in the way
        self.repair_left: Counter[str] = Counter()
        # --lock-avoidance priority: lowered after each collision in LocateBeacon.
        self.priority = np.zeros(n)
        self.recruit_attempts = 0  # counted by the recruits (each LocateBeacon entry)
        # Each recruit's beacon fixes fused with its odometry (shapec.formers.dam.beacon_fix).
        self.fixes: dict[int, tuple[RecruitBrain, BeaconFix]] = {}
        self.failed_recruits = 0
        # Recruits that gave up, by the cell they were called to and their reason (what a
        # time-out reports, shapec.formers.dam.blocked).
        self.give_ups: dict[Cell, Counter[str]] = {}
        self._init_homing()  # --param home_range: free robots keep near the organism

    # ------------------------------------------------------------------ one tick
    def step(
        self,
        t: float,
        tick: int,
        sensors: SensorFrame,
        swarm_inbox: dict[int, list[SwarmMessage]],
        bus_inbox: dict[int, list[BusMessage]],
    ) -> Actions:
        n = self.n
        act = Actions(v=np.zeros(n), w=np.zeros(n))
        if sensors.wheels_locked is not None:
            self._wheel_faults(t, sensors.wheels_locked, act)
        if sensors.obstacles_seen is not None:  # each robot remembers what it has sensed
            if self.seen_obstacles is None:
                self.seen_obstacles = sensors.obstacles_seen.copy()
            else:
                self.seen_obstacles |= sensors.obstacles_seen
        if self.watch:
            self.watch_units(sensors, t, act)
        for i in sorted(swarm_inbox):
            self._on_swarm(i, swarm_inbox[i], t, sensors, act)
        self._members_bus(bus_inbox, t, sensors, act)
        self._tick_members(t, sensors, act)
        for i in sorted(self.recruits):
            self._tick_recruit(i, t, sensors, act)
        for i in sorted(self.leavers):
            self._tick_leaver(i, t, sensors, act)
        self._flock_and_recover(t, tick, sensors, act)
        if self.home is not None:
            self._homing(t, tick, sensors, swarm_inbox, act)
        return act

    def _wheel_faults(self, t: float, locked: np.ndarray, act: Actions) -> None:
        """Free robots whose encoders report locked wheels leave the swarm for good; one that
        was being recruited tells its recruiter (MSG-Restart), which calls for another."""
        new = np.flatnonzero(locked & (self.state != FAILED))
        for i in new:
            i = int(i)
            if i in self.modules or i in self.leavers:
                continue  # docked: the wheels no longer matter
            if i in self.recruits:
                self._recruit_failed(i, t, "wheels locked", act, tell=True)
            self.state[i] = FAILED
            act.events.append((i, "wheel_fault", f"robot {i}: wheels locked, out of the swarm",
                               "WARN"))  # fmt: skip

    def _on_swarm(
        self, i: int, msgs: list[SwarmMessage], t: float, sensors: SensorFrame, act: Actions
    ) -> None:
        if i in self.modules:
            self._module_heard(i, msgs, t, act)
        elif i in self.recruits:
            self._recruit_heard(i, msgs, t, sensors, act)
        elif self.state[i] == FLOCKING and i not in self.no_units:
            self._free_heard(i, msgs, t, sensors, act)
