"""A docked robot's own logic: Recruitment sessions, the token, branches, Disassembly.

One ``ModuleBrain`` per organism member. It knows its organism id, its lattice cell and heading,
its parent and children (robot ids), the organism map it learned from welcome and joined notices,
and what it must still recruit:

* sequential (the thesis): the token carries the edited plan ``(recruiter org id, side)``; the
  holder recruits its own entries one after another, then hands each child the part of the plan
  for the child's subtree (computed from the plan alone) and waits for the child's DONE;
* parallel (Liu and Winfield): a module splits its symbol-sequence branch at its top-level pairs
  and recruits on all those sides at once, handing each new child its branch and the holds of
  the child's subtree (``shapec.formers.dam.holds``). A side whose module holds on others is
  HELD (no beacon) until every module it waits for is in the organism map, and held again if
  one of them leaves before the side's recruit is engaged.

A recruitment session on one side: CALLING (the beacon is on; candidates answer), INVITED (the
smallest candidate ID, or with ``--lock-avoidance priority`` the highest priority, was asked),
HELD (parallel: waiting for the modules the compiler's schedule docks first), ENGAGED (the
recruit answered MSG-InRange and approaches; the beacon is off), LOCKING
(MSG-DockingReady came; the docking units lock; if they do not, back to ENGAGED while the
recruit docks again, at most ``dock_retries`` times), WAITING (after a failed recruit,
``recruit_wait`` seconds of silence).
"""

from __future__ import annotations

import dataclasses
import itertools
from dataclasses import dataclass, field

from shapec.compiler.dam import ZERO, split_branches
from shapec.formers.dam.config import DamConfig
from shapec.formers.dam.geometry import direction_of, side_geometry
from shapec.formers.dam.holds import HoldEntry, Holds, subtree, wire
from shapec.formers.dam.messages import (
    Beacon,
    BusKind,
    BusMessage,
    Kind,
    SwarmMessage,
)
from shapec.formers.dam.relay import mouth
from shapec.lattice import DIRECTIONS, SIDE_INDEX, Cell, child_pose

PlanEntry = tuple[int, str]

CALLING, INVITED, ENGAGED, LOCKING, WAITING = "calling", "invited", "engaged", "locking", "waiting"
HELD = "held"
#: Phases a missing hold sends back to HELD (the recruit is not yet on its way).
_UNENGAGED = (CALLING, INVITED, WAITING)


@dataclass
class Session:
    """Recruiting one module on one side."""

    side: int  # own side index 0..3
    letter: str  # plan side letter (F R B L for the seed, L M R for others)
    new_org: int  # organism id the recruited module will get
    branch: tuple[str, ...] = ()  # parallel: what the new module receives
    size: int = 1  # parallel: modules in the new module's subtree (its ids are contiguous)
    waits: tuple[HoldEntry, ...] = ()  # parallel: modules docked before this side calls
    phase: str = CALLING
    since: float = 0.0
    invitee: int | None = None
    candidates: set[int] = field(default_factory=set)
    priority: dict[int, float] = field(default_factory=dict)  # candidate -> its priority
    lock_failures: int = 0  # dockings of the current recruit whose units did not lock
    first_candidate: float = 0.0  # when the first of the current candidates answered
    # The last beacon message and what it was made from (phase, invitee, organism points).
    message: tuple[object, ...] = field(default=(), repr=False, compare=False)
    relayed: bool = False  # called relay_after with no candidate: relayed from then on
    # The relayed beacon and what it was made from (the beacon message, the map's version).
    relay: tuple[object, ...] = field(default=(), repr=False, compare=False)
    # Called wide_call_after with no candidate: the beacon it was made from and the wide call.
    wide: tuple[object, ...] = field(default=(), repr=False, compare=False)
    # Since when no recruit has been on its way to this side (the session's start, then each
    # recruit's end): what a time-out reports as "no recruit answered for".
    quiet_since: float = -1.0

    def __post_init__(self) -> None:
        if self.quiet_since < 0.0:
            self.quiet_since = self.since


@dataclass
class Effects:
    """What a module asks of the world and the channels in one tick."""

    swarm: list[SwarmMessage] = field(default_factory=list)
    bus: list[BusMessage] = field(default_factory=list)
    locks: list[tuple[int, int, int, Cell, int]] = field(default_factory=list)
    unlock: bool = False
    events: list[tuple[str, str, str]] = field(default_factory=list)  # kind, text, level


class MemberMap(dict[Cell, int]):
    """The organism map a module learned (lattice cell -> org id). It counts the changes that
    may drop or reorder cells (``rewrites``); new cells only ever go to the end, so what is
    derived from the cells in order (the beacon's organism points) can be extended instead of
    computed again."""

    rewrites = 0

    def __delitem__(self, key: Cell) -> None:
        self.rewrites += 1
        super().__delitem__(key)

    def pop(self, key: Cell, *default: int) -> int:  # type: ignore[override]
        self.rewrites += 1
        return super().pop(key, *default)

    def popitem(self) -> tuple[Cell, int]:
        self.rewrites += 1
        return super().popitem()

    def clear(self) -> None:
        self.rewrites += 1
        super().clear()

    def update(self, *args: object, **kwargs: int) -> None:  # type: ignore[override]
        self.rewrites += 1
        super().update(*args, **kwargs)  # type: ignore[arg-type]

    def __ior__(self, other: object) -> MemberMap:  # type: ignore[override]
        self.rewrites += 1
        return super().__ior__(other)  # type: ignore[return-value]


@dataclass
class ModuleBrain:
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
    # organism_points() as last computed, and the map, its version and the pose it came from
    _points: tuple[object, ...] = field(default=(), init=False, repr=False, compare=False)

    def __setattr__(self, name: str, value: object) -> None:
        if name == "members" and type(value) is not MemberMap:
            value = MemberMap(value)  # type: ignore[arg-type]
        object.__setattr__(self, name, value)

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

    def organism_points(self) -> tuple[tuple[float, float], ...]:
        """World centres of the organism's modules, from the map and the own pose (the same
        tuple until the map or the pose changes; cells that joined are appended to it)."""
        members = self.members
        key = (members, members.rewrites, self.pose, self.cell)
        cached = self._points
        x, y = self.pose[0], self.pose[1]
        cx, cy = self.cell
        if cached and cached[0] is members and cached[1:4] == key[1:]:
            points: tuple[tuple[float, float], ...] = cached[4]  # type: ignore[assignment]
            if len(points) == len(members):
                return points
            new = itertools.islice(members, len(points), None)
            points += tuple((x + mx - cx, y + my - cy) for (mx, my) in new)
        else:
            points = tuple((x + mx - cx, y + my - cy) for (mx, my) in members)
        self._points = (*key, points)
        return points

    # ------------------------------------------------------------------ starting work
    def take_token(self, plan_start: int, plan: tuple[PlanEntry, ...], t: float, fx: Effects):
        """Sequential: receive the token with the edited plan."""
        self.has_token = True
        self.plan_start, self.plan = plan_start, plan
        self.todo = []
        for entry in plan:
            if entry[0] != self.org_id:
                break
            self.todo.append((entry[1], plan_start + len(self.todo) + 1))
        self.child_queue = None
        fx.events.append(("token", f"module {self.org_id} holds the token", "INFO"))
        self._proceed_sequential(t, fx)

    def start_branch(
        self, branch: tuple[str, ...], t: float, fx: Effects, holds: Holds | None = None
    ) -> None:
        """Parallel: split the received branch and recruit on every side at once; a side
        whose module holds on modules not yet docked starts HELD."""
        self.branch = branch
        self.parallel_started = True
        if holds is not None:
            self.holds = dict(holds)
        inner = list(branch) if self.is_seed else list(branch[1:-1])
        pos = 0
        for sub in split_branches(inner):
            letter = sub[0]
            if not self.is_seed and letter == "B":
                letter = "M"
            nonzero_before = sum(1 for s in inner[:pos] if s != ZERO)
            new_org = self.org_id + 1 + nonzero_before
            size = sum(1 for s in sub if s != ZERO)
            side = self.letter_side(letter)
            pos += len(sub)
            if side in self.children:  # kept module already there: pass its branch on
                child = self.children[side]
                self.open_children.add(child)
                fx.bus.append(
                    BusMessage(BusKind.WELCOME, self.robot, child, org_id=new_org,
                               branch=tuple(sub), parent=self.robot,
                               holds=wire(subtree(self.holds, new_org, size)))
                )  # fmt: skip
                continue
            sess = Session(side, letter, new_org, tuple(sub), since=t, size=size,
                           waits=self.holds.get(new_org, ()))  # fmt: skip
            self.sessions[side] = sess
            if self.missing(sess):
                self._hold(sess, t, fx)
        self._check_parallel_done(fx)

    def missing(self, sess: Session) -> list[int]:
        """The modules ``sess`` waits for that are not (or no longer) in the organism map."""
        return [m for m, cell in sess.waits if self.members.get(cell, -1) < 0]

    def _hold(self, sess: Session, t: float, fx: Effects, again: bool = False) -> None:
        """Side ``sess`` stops calling until the modules it waits for are docked."""
        sess.phase, sess.since, sess.invitee = HELD, t, None
        sess.candidates.clear()
        sess.priority.clear()
        missing = self.missing(sess)
        word = "module" if len(missing) == 1 else "modules"
        text = f"side {sess.letter} held{' again' if again else ''}: waits for {word} " + (
            ", ".join(str(m) for m in missing)
        )
        fx.events.append(("held", text, "INFO"))

    def _check_parallel_done(self, fx: Effects) -> None:
        if self.parallel_started and not self.sessions and not self.open_children:
            self._subtree_done(fx)

    def _subtree_done(self, fx: Effects) -> None:
        if self.complete:
            return
        self.complete = True
        if self.parent is None:
            fx.bus.append(BusMessage(BusKind.COMPLETE, self.robot))
            fx.events.append(("finished", "organism complete", "INFO"))
        else:
            fx.bus.append(BusMessage(BusKind.DONE, self.robot, self.parent, org_id=self.org_id))

    def _proceed_sequential(self, t: float, fx: Effects) -> None:
        if self.sessions or self.waiting_child is not None:
            return
        while self.todo:
            letter, new_org = self.todo.pop(0)
            side = self.letter_side(letter)
            if side in self.children:  # kept in a reconfiguration
                self.child_org[new_org] = self.children[side]
                continue
            self.sessions[side] = Session(side, letter, new_org, since=t)
            return
        if self.child_queue is None:
            self.child_queue = self._split_children()
        while self.child_queue:
            child_org, start, entries = self.child_queue.pop(0)
            if not entries:
                continue
            robot = self.child_org[child_org]
            self.waiting_child = robot
            self.has_token = False
            fx.bus.append(
                BusMessage(BusKind.TOKEN, self.robot, robot, plan_start=start, plan=entries)
            )
            fx.events.append(("token", f"token to module {child_org}", "INFO"))
            return
        self.has_token = False
        self._subtree_done(fx)

    def _split_children(self) -> list[tuple[int, int, tuple[PlanEntry, ...]]]:
        """The plan after the own entries, cut into each child's contiguous subtree part."""
        n_own = 0  # the own entries come first (preorder token)
        for entry in self.plan:
            if entry[0] != self.org_id:
                break
            n_own += 1
        # Entry k of the whole plan recruits module k + 1.
        kids = [self.plan_start + k + 1 for k in range(n_own)]
        out: list[tuple[int, int, tuple[PlanEntry, ...]]] = []
        k = n_own
        for child in kids:
            subtree = {child}
            start = k
            while k < len(self.plan) and self.plan[k][0] in subtree:
                subtree.add(self.plan_start + k + 1)
                k += 1
            out.append((child, self.plan_start + start, tuple(self.plan[start:k])))
        return out

    # ------------------------------------------------------------------ messages
    def on_swarm(self, msg: SwarmMessage, t: float, fx: Effects) -> None:
        if msg.kind == Kind.UNDOCKED:
            self._child_left(msg.sender, msg.org_id, t, fx)
            return
        if msg.recruiter != self.robot or msg.side is None:
            return
        sess = self.sessions.get(msg.side)
        if sess is None:
            return
        if msg.kind == Kind.CANDIDATE:
            if sess.phase == CALLING:
                if not sess.candidates:
                    sess.first_candidate = t
                sess.candidates.add(msg.sender)
                sess.priority[msg.sender] = msg.priority
            return
        if (
            msg.kind == Kind.IN_RANGE
            and msg.sender == sess.invitee
            and sess.phase in (ENGAGED, LOCKING)
        ):
            return  # a repeated answer (the recruit resends it when an invitation repeats)
        if msg.kind == Kind.IN_RANGE and (msg.sender != sess.invitee or sess.phase != INVITED):
            # A late answer to an invitation already dropped: call that robot off.
            fx.swarm.append(
                SwarmMessage(Kind.RESTART, self.robot, self.pose[:2], self.cfg.comm_range,
                             to=msg.sender, recruiter=self.robot, side=sess.side)
            )  # fmt: skip
            return
        if msg.sender != sess.invitee:
            return
        if msg.kind == Kind.IN_RANGE and sess.phase == INVITED:
            sess.phase, sess.since, sess.lock_failures = ENGAGED, t, 0
            self.attempts += 1
            fx.events.append(
                ("recruit_started", f"robot {msg.sender} approaches side {sess.letter}", "INFO")
            )
        elif msg.kind == Kind.RESTART and sess.phase in (ENGAGED, LOCKING):
            self._fail(sess, t, fx, f"robot {msg.sender} gave up")
        elif msg.kind == Kind.DOCKING_READY and sess.phase == ENGAGED:
            cell, heading = child_pose(self.cell, self.heading, sess.letter)
            fx.locks.append((msg.sender, self.robot, sess.side, cell, heading))
            sess.phase, sess.since = LOCKING, t

    def _child_left(self, robot: int, org: int | None, t: float, fx: Effects) -> None:
        """MSG-UnDocked from a former child: forget it and tell the organism."""
        for side, child in list(self.children.items()):
            if child != robot:
                continue
            del self.children[side]
            d = direction_of(self.heading, side)
            cell = (self.cell[0] + DIRECTIONS[d][0], self.cell[1] + DIRECTIONS[d][1])
            self.members.pop(cell, None)
            fx.bus.append(BusMessage(BusKind.LEFT, self.robot, None, org_id=org, cell=cell))
            if self.is_seed:
                self._module_left(org, t, fx)

    def _fail(self, sess: Session, t: float, fx: Effects, why: str) -> None:
        fx.events.append(("restart", f"recruit on side {sess.letter} failed: {why}", "WARN"))
        sess.phase, sess.since, sess.invitee = WAITING, t, None
        sess.quiet_since = t
        sess.candidates.clear()
        sess.priority.clear()

    def on_bus(self, msg: BusMessage, t: float, fx: Effects) -> None:
        if msg.kind == BusKind.TOKEN:
            self.take_token(msg.plan_start, msg.plan, t, fx)
        elif msg.kind == BusKind.DONE:
            if self.cfg.recruit == "sequential" and msg.sender == self.waiting_child:
                self.waiting_child = None
                self.has_token = True
                self._proceed_sequential(t, fx)
            elif msg.sender in self.open_children:
                self.open_children.discard(msg.sender)
                self._check_parallel_done(fx)
        elif msg.kind == BusKind.JOINED and msg.cell is not None and msg.org_id is not None:
            self.members[msg.cell] = msg.org_id
        elif msg.kind == BusKind.LEFT and msg.cell is not None:
            self.members.pop(msg.cell, None)
            if self.is_seed:
                self._module_left(msg.org_id, t, fx)
        elif msg.kind == BusKind.LEAVE:
            if self.org_id in msg.leaving:
                self.leaving = True
            elif msg.renumber:
                self.org_id = dict(msg.renumber).get(self.org_id, self.org_id)
                self.child_org = {}
            if msg.renumber:
                old_to_new = dict(msg.renumber)
                # Leaving modules stay on the map (id -1) until they are gone.
                self.members = {c: old_to_new.get(o, -1) for c, o in self.members.items()}
        elif msg.kind == BusKind.WELCOME and msg.branch:
            self.org_id = msg.org_id if msg.org_id is not None else self.org_id
            self.start_branch(msg.branch, t, fx)

    def _module_left(self, org: int | None, t: float, fx: Effects) -> None:
        if org in self.leave_pending:
            self.leave_pending.discard(org)
            if not self.leave_pending:
                self.start_growth(t, fx)

    def start_growth(self, t: float, fx: Effects) -> None:
        """The seed starts (re)growing the target organism."""
        fx.events.append(("token", "growth starts", "INFO"))
        if self.cfg.recruit == "sequential":
            assert self.target_plan is not None
            self.take_token(0, self.target_plan, t, fx)
        else:
            assert self.target_sequence is not None
            self.start_branch(self.target_sequence, t, fx)  # with the holds seeding gave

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
        known = tuple((c, o) for c, o in self.members.items())
        sub = wire(subtree(self.holds, sess.new_org, sess.size)) if self.holds else ()
        fx.bus.append(
            BusMessage(BusKind.WELCOME, self.robot, robot, org_id=sess.new_org, cell=cell,
                       heading=heading, parent=self.robot, branch=sess.branch, cells=known,
                       holds=sub)
        )  # fmt: skip
        fx.bus.append(BusMessage(BusKind.JOINED, self.robot, None, org_id=sess.new_org, cell=cell))
        fx.events.append(("docked", f"robot {robot} docked as module {sess.new_org}", "INFO"))
        if self.cfg.recruit == "sequential":
            self._proceed_sequential(t, fx)
        else:
            self.open_children.add(robot)

    # ------------------------------------------------------------------ tick
    def tick(self, t: float, fx: Effects) -> None:
        """Run the recruitment sessions: beacons, invitations, time-outs."""
        c = self.cfg
        for sess in list(self.sessions.values()):
            if sess.waits:
                if sess.phase == HELD:
                    if self.missing(sess):
                        continue
                    sess.phase, sess.since = CALLING, t
                    done = ", ".join(str(m) for m, _ in sess.waits)
                    fx.events.append(("released", f"side {sess.letter} released: "
                                      f"module{'s' if len(sess.waits) > 1 else ''} {done} docked",
                                      "INFO"))  # fmt: skip
                elif sess.phase in _UNENGAGED and self.missing(sess):
                    self._hold(sess, t, fx, again=True)
                    continue
            if sess.phase == WAITING:
                if t - sess.since < c.recruit_wait:
                    continue
                sess.phase, sess.since = CALLING, t
            if sess.phase == INVITED and t - sess.since > c.invite_timeout:
                sess.phase, sess.since, sess.invitee = CALLING, t, None
            if sess.phase == ENGAGED and t - sess.since > c.approach_timeout + 2.0:
                self._fail(sess, t, fx, "approach never finished")
                continue
            if sess.phase == LOCKING:
                continue
            if sess.phase == CALLING and sess.candidates and self._chosen(sess, t):
                sess.invitee = self._pick(sess)
                sess.candidates.clear()
                sess.priority.clear()
                sess.phase, sess.since = INVITED, t
            if sess.phase in (CALLING, INVITED):
                fx.swarm.append(self._beacon_message(sess))
            if sess.phase == CALLING:
                self._relay(sess, t, fx)
                self._call_wide(sess, t, fx)

    def _chosen(self, sess: Session, t: float) -> bool:
        """Time to invite: at once by ID. By priority at once too when a candidate has the top
        priority (0: it never collided); else the recruiter gathers candidates for
        ``candidate_window`` so that a better one can answer (with one candidate at a time
        priorities would never matter)."""
        if self.cfg.lock_avoidance != "priority":
            return True
        if max(sess.priority.get(r, 0.0) for r in sess.candidates) >= 0.0:
            return True
        return t - sess.first_candidate >= self.cfg.candidate_window - 1e-9

    def _pick(self, sess: Session) -> int:
        """The candidate to invite: the smallest ID ("id"), or the highest priority, ties to
        the smallest ID ("priority", the thesis' proposed fix for recruitment locks)."""
        if self.cfg.lock_avoidance == "priority":
            return min(sess.candidates, key=lambda r: (-sess.priority.get(r, 0.0), r))
        return min(sess.candidates)

    def _beacon_message(self, sess: Session) -> SwarmMessage:
        """The session's beacon (messages are immutable: the same one while nothing it
        tells has changed)."""
        points = self.organism_points()
        last = sess.message
        if last and last[0] == sess.phase and last[1] == sess.invitee and last[2] is points:
            return last[3]  # type: ignore[return-value]
        msg = self._new_beacon_message(sess, points)
        sess.message = (sess.phase, sess.invitee, points, msg)
        return msg

    def _new_beacon_message(
        self, sess: Session, points: tuple[tuple[float, float], ...]
    ) -> SwarmMessage:
        c = self.cfg
        x, y, _ = self.pose
        face, normal, goal, dock = side_geometry(x, y, self.heading, sess.side, c.approach_gap)
        cell, heading = child_pose(self.cell, self.heading, sess.letter)
        beacon = Beacon(
            recruiter=self.robot, side=sess.side, point=face, normal=normal, goal=goal,
            dock=dock, cell=cell, heading=heading, organism=points,
        )  # fmt: skip
        if sess.phase == INVITED:
            return SwarmMessage(Kind.RECRUITMENT, self.robot, face, c.comm_range,
                                to=sess.invitee, recruiter=self.robot, beacon=beacon)  # fmt: skip
        return SwarmMessage(
            Kind.RECRUITMENT, self.robot, face, c.recruit_range, recruiter=self.robot, beacon=beacon
        )

    def _relay(self, sess: Session, t: float, fx: Effects) -> None:
        """A side calling ``relay_after`` with no candidate: the organism shines its beacon
        from the mouth of the side's pocket too (``relay.mouth``; none outside a pocket)."""
        c = self.cfg
        if not sess.relayed:
            if c.relay_after <= 0 or sess.candidates or t - sess.since < c.relay_after:
                return
            sess.relayed = True
        beacon = self._beacon_message(sess)
        members = self.members
        key = (len(members), members.rewrites)  # the map's version: what the mouth is from
        if sess.relay and sess.relay[0] is beacon and sess.relay[1:3] == key:
            msg = sess.relay[3]
        else:
            msg = self._new_relay_message(sess, beacon)
            if msg is not None and not sess.relay:
                fx.events.append(("relayed", f"side {sess.letter} relayed: nobody answered "
                                  f"for {t - sess.since:.0f} s", "INFO"))  # fmt: skip
            sess.relay = (beacon, *key, msg)
        if msg is not None:
            fx.swarm.append(msg)  # type: ignore[arg-type]

    def _call_wide(self, sess: Session, t: float, fx: Effects) -> None:
        """A side calling ``wide_call_after`` with no candidate: from then on the whole
        organism shines its beacon, to every free robot within ``recruit_range`` of a module
        (the organism's bus carries the answers). Only in sequential recruitment, where the
        whole organism waits for the one side that calls: in parallel recruitment many sides
        call at once, pockets are relayed, and a big organism's call heard all around it
        brought recruits from other pockets that could not reach the side (gear seed 0 stalled
        at 1,129 of 1,148). A recruit heard from afar plans its approach around the
        organism's map, so the thesis' P-controller, which drives straight at the goal, never
        calls wide."""
        c = self.cfg
        if not sess.wide:
            if (c.wide_call_after <= 0 or c.recruit != "sequential" or c.approach == "pcontrol"
                    or sess.candidates or t - sess.since < c.wide_call_after):  # fmt: skip
                return
            why = f"nobody answered for {t - sess.since:.0f} s"
            fx.events.append(
                ("called wide", f"side {sess.letter} called from the whole organism: {why}", "INFO")
            )
        beacon = self._beacon_message(sess)
        if not sess.wide or sess.wide[0] is not beacon:
            sess.wide = (beacon, dataclasses.replace(beacon, wide=True))
        fx.swarm.append(sess.wide[1])  # type: ignore[arg-type]

    def _new_relay_message(self, sess: Session, beacon: SwarmMessage) -> SwarmMessage | None:
        assert beacon.beacon is not None
        found = mouth(self.members, beacon.beacon.cell)
        if found is None:
            return None
        x, y = self.pose[0] + found[0] - self.cell[0], self.pose[1] + found[1] - self.cell[1]
        return dataclasses.replace(beacon, origin=(x, y), relayed=True)

    def beacon_target(self) -> tuple[float, float] | None:
        """The approach goal of the first engaged session (the thesis' black cross)."""
        for sess in self.sessions.values():
            if sess.phase in (ENGAGED, LOCKING, INVITED):
                _, _, goal, _ = side_geometry(
                    self.pose[0], self.pose[1], self.heading, sess.side, self.cfg.approach_gap
                )
                return goal[0], goal[1]
        return None
