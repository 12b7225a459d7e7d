"""A docked robot's own logic: one ``ModuleBrain`` per organism member.

It knows its organism id, its lattice cell and heading, its parent and children (robot ids),
the organism map it learned from welcome and joined notices, and what it must still recruit.
Its jobs live in one module each, mixed into the brain, which holds their common state:

* ``shapec.formers.dam.membership``: the organism map and its changes (JOINED, LEFT, LEAVE);
* ``shapec.formers.dam.growth``: the sequential token and the parallel branches (what to recruit);
* ``shapec.formers.dam.calling``: the recruitment sessions (candidates, invitations, holds,
  time-outs; phases in ``shapec.formers.dam.session``);
* ``shapec.formers.dam.beacons``: the beacon a calling side sends, relayed and called wide;
* here: the bus dispatch and the docking handshake (the units lock, the recruit is welcomed).
"""

from __future__ import annotations

from dataclasses import dataclass, field

from shapec.formers.dam.beacons import Beacons
from shapec.formers.dam.calling import Calling
from shapec.formers.dam.config import DamConfig
from shapec.formers.dam.growth import Growth
from shapec.formers.dam.holds import Holds, subtree, wire
from shapec.formers.dam.membership import MemberMap, Membership
from shapec.formers.dam.messages import BusKind, BusMessage, Kind, SwarmMessage
from shapec.formers.dam.repair import Repair
from shapec.formers.dam.session import (
    CALLING,
    ENGAGED,
    HELD,
    INVITED,
    LOCKING,
    WAITING,
    Effects,
    PlanEntry,
    Session,
)
from shapec.lattice import SIDE_INDEX, Cell, child_pose

__all__ = [
    "CALLING", "ENGAGED", "HELD", "INVITED", "LOCKING", "WAITING",
    "Effects", "MemberMap", "ModuleBrain", "PlanEntry", "Session",
]  # fmt: skip


@dataclass
class ModuleBrain(Membership, Growth, Calling, Beacons, Repair):
    robot: int
    org_id: int
    cell: Cell
    heading: int
    cfg: DamConfig
    pose: tuple[float, float, float]
    parent: int | None = None
    children: dict[int, int] = field(default_factory=dict)  # own side -> child robot id
    child_org: dict[int, int] = field(default_factory=dict)  # child org id -> robot id
    members: dict[Cell, int] = field(default_factory=dict)  # lattice cell -> org id
    sessions: dict[int, Session] = field(default_factory=dict)
    # sequential
    has_token: bool = False
    plan_start: int = 0
    plan: tuple[PlanEntry, ...] = ()
    todo: list[tuple[str, int]] = field(default_factory=list)  # own (letter, new org id)
    child_queue: list[tuple[int, int, tuple[PlanEntry, ...]]] | None = None
    waiting_child: int | None = None
    # parallel
    branch: tuple[str, ...] = ()
    open_children: set[int] = field(default_factory=set)  # robots whose DONE is awaited
    holds: Holds = field(default_factory=dict)  # the own subtree's holds (runtime ids)
    parallel_started: bool = False
    # reconfiguration
    leaving: bool = False
    leave_pending: set[int] = field(default_factory=set)  # org ids the seed waits to leave
    target_plan: tuple[PlanEntry, ...] | None = None
    target_sequence: tuple[str, ...] | None = None
    complete: bool = False
    attempts: int = 0
    successes: int = 0
    # self-repair (the seed's): open vacancies (cell -> when heard) and each repair's duration,
    # and the cells to grow again (lost with a vacancy or taken off as a blocking part)
    vacancies: dict[Cell, float] = field(default_factory=dict)
    repairs: list[float] = field(default_factory=list)
    regrow: set[Cell] = field(default_factory=set)
    # the seed: each vacancy's lost part (cell -> its cells and ids), the cells whose joining
    # makes it look at an open vacancy again, and the cells a vacancy's blocking part took off
    lost_parts: dict[Cell, tuple[tuple[Cell, int], ...]] = field(default_factory=dict)
    watch: dict[Cell, frozenset[Cell]] = field(default_factory=dict)
    dismantled: dict[Cell, frozenset[Cell]] = field(default_factory=dict)
    # self-repair: own sides whose child leaves as a blocking part, to grow again (-> waits)
    regrow_sides: dict[int, tuple[tuple[int, Cell], ...]] = field(default_factory=dict)
    leave_reason: str = ""  # self-repair: why this module leaves (cut_off, blocking)
    # organism_points() as last computed, and the map, its version and the pose it came from
    _points: tuple[object, ...] = field(default=(), init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        self.members.setdefault(self.cell, self.org_id)

    @property
    def is_seed(self) -> bool:
        return self.parent is None

    @property
    def recruiting(self) -> bool:
        """A side is calling or being recruited (held sides do not count: no beacon)."""
        return any(s.phase != HELD for s in self.sessions.values())

    def letter_side(self, letter: str) -> int:
        return SIDE_INDEX[letter]

    def on_bus(self, msg: BusMessage, t: float, fx: Effects) -> None:
        if msg.kind == BusKind.TOKEN:
            self.take_token(msg.plan_start, msg.plan, t, fx)
        elif msg.kind == BusKind.DONE:
            self.on_done(msg.sender, t, fx)
        elif msg.kind in (BusKind.JOINED, BusKind.LEFT, BusKind.LEAVE):
            self.on_membership(msg, t, fx)
            repairing = self.vacancies or self.regrow
            if msg.kind == BusKind.JOINED and msg.cell is not None and repairing:
                self.filled(msg.cell, t, fx)
        elif msg.kind == BusKind.VACANT:
            self.on_vacant(msg, t, fx)
        elif msg.kind == BusKind.DISMANTLE:
            self.on_dismantle(msg, t, fx)
        elif msg.kind == BusKind.CUT:
            self.leave_for_repair("cut_off", fx)
        elif msg.kind == BusKind.WELCOME and msg.branch:
            self.org_id = msg.org_id if msg.org_id is not None else self.org_id
            self.start_branch(msg.branch, t, fx)

    def confirm_lock(self, side: int, robot: int, ok: bool, t: float, fx: Effects) -> None:
        """The docking units on ``side`` reported whether the lock to ``robot`` held."""
        sess = self.sessions.get(side)
        if sess is None or sess.phase != LOCKING:
            return
        if not ok and sess.lock_failures < self.cfg.dock_retries:
            # The recruit sees its own units unlocked and docks again; wait for its next try.
            sess.lock_failures += 1
            sess.phase, sess.since = ENGAGED, t
            fx.events.append(
                ("dock_retry", f"side {sess.letter}: units did not lock, robot {robot} retries",
                 "WARN")
            )  # fmt: skip
            return
        if not ok:
            fx.swarm.append(
                SwarmMessage(Kind.RESTART, self.robot, self.pose[:2], self.cfg.comm_range,
                             to=robot, recruiter=self.robot)
            )  # fmt: skip
            self._fail(sess, t, fx, "lock failed")
            return
        cell, heading = child_pose(self.cell, self.heading, sess.letter)
        self.successes += 1
        self.children[side] = robot
        self.child_org[sess.new_org] = robot
        self.members[cell] = sess.new_org
        del self.sessions[side]
        known = self.members.snapshot()  # shares the organism's facts, not a copy of them
        sub = wire(subtree(self.holds, sess.new_org, sess.size)) if self.holds else ()
        fx.bus.append(
            BusMessage(BusKind.WELCOME, self.robot, robot, org_id=sess.new_org, cell=cell,
                       heading=heading, parent=self.robot, branch=sess.branch, cells=known,
                       holds=sub)
        )  # fmt: skip
        fx.bus.append(BusMessage(BusKind.JOINED, self.robot, None, org_id=sess.new_org, cell=cell))
        fx.events.append(("docked", f"robot {robot} docked as module {sess.new_org}", "INFO"))
        if not sess.repair and (self.vacancies or self.regrow):
            self.filled(cell, t, fx)  # the seed's own docking: on a way in it watches?
        if sess.repair:  # a vacancy filled: growth goes on where the repair held it
            if sess.plan:  # sequential: the new module grows its subtree with a token
                fx.bus.append(BusMessage(BusKind.TOKEN, self.robot, robot,
                                         plan_start=sess.plan_start, plan=sess.plan))  # fmt: skip
                if self.waiting_child == -1:  # the token waited for the child lost
                    self.waiting_child = robot
            self.filled(cell, t, fx)
            if self.cfg.recruit == "parallel":
                self.open_children.add(robot)  # its DONE re-checks this subtree
            elif self.has_token:
                self._proceed_sequential(t, fx)
        elif self.cfg.recruit == "sequential":
            self._proceed_sequential(t, fx)
        else:
            self.open_children.add(robot)
