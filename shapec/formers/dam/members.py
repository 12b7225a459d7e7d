"""The organism members at work: their messages (swarm and bus), welcomes, ticks and
Disassembly.

A member's swarm messages and bus frames go to its brain (``ModuleBrain``); a docked recruit's
WELCOME makes it a member; each tick the busy members (recruitment sessions, or leaving) run,
the docking units' locks are confirmed, and a leaving module backs away from its parent.
``Members`` is that part of ``SwarmController``.
"""

from __future__ import annotations

import math
from collections import Counter

import numpy as np

from shapec.formers.dam.brain import Effects, ModuleBrain
from shapec.formers.dam.channels import BusInbox, SharedFrames
from shapec.formers.dam.config import DamConfig
from shapec.formers.dam.fsm import Actions, Leaver, SensorFrame, State
from shapec.formers.dam.member_map import Feed
from shapec.formers.dam.messages import BusKind, BusMessage, Kind, SwarmMessage
from shapec.formers.dam.recruit import RecruitBrain


class Members:
    """The members' messages and ticks of a ``SwarmController`` (the fields are its)."""

    cfg: DamConfig
    state: np.ndarray
    modules: dict[int, ModuleBrain]
    recruits: dict[int, RecruitBrain]
    leavers: dict[int, Leaver]
    early_bus: dict[int, list[BusMessage]]
    _busy: set[int]
    formed: bool
    no_units: set[int]
    repair_left: Counter[str]
    watch: bool
    feed: Feed
    fed: np.ndarray

    def _module_heard(self, i: int, msgs: list[SwarmMessage], t: float, act: Actions) -> None:
        """Member i's swarm messages (recruits' answers, a former child's MSG-UnDocked)."""
        brain = self.modules[i]
        fx = Effects()
        for m in msgs:
            brain.on_swarm(m, t, fx)
        self._apply(i, fx, act)
        self._module_state(brain)

    def _members_bus(self, inbox: BusInbox, t: float, sensors: SensorFrame, act: Actions) -> None:
        """This tick's bus frames, robot by robot in id order (each robot's brain is its own:
        the order only fixes the order of what they send)."""
        if isinstance(inbox, SharedFrames) and not self.watch:
            self._shared_bus(inbox, t, sensors, act)
            return
        if isinstance(inbox, SharedFrames):
            inbox = inbox.expanded()
        for i in sorted(inbox):
            self._on_bus(i, inbox[i], t, sensors, act)

    def _shared_bus(
        self, frames: SharedFrames, t: float, sensors: SensorFrame, act: Actions
    ) -> None:
        """The one organism's frames, its JOINED notices once for all the members' maps.

        A member whose map follows the organism's feed and that gets nothing but JOINED
        notices in a tick would only enter them in its map (``_only_mapped``): they go to the
        feed, which its map reads when next used. The other robots that hear a frame (a
        frame to them, a broadcast of another kind, a map not following the feed: a new or
        docked robot) get their frames as a per-robot bus gives them, before the notices
        enter the feed (their maps skip them there). Members that a JOINED wakes (asleep,
        or repeating their last tick) are woken as ``_only_mapped`` would."""
        feed, fed, modules = self.feed, self.fed, self.modules
        for i in np.flatnonzero(fed & ~frames.docked).tolist():  # off the bus: units open
            brain = modules.get(i)
            if brain is not None:
                brain.members.unfollow()
            fed[i] = False
        hearers = frames.hearers
        joined = all(m.kind is BusKind.JOINED and m.cell is not None and m.org_id is not None
                     for m in frames.shared)  # fmt: skip
        eager = sorted({*frames, *(hearers[~fed[hearers]] if joined else hearers).tolist()})
        for i in eager:
            msgs = frames.frames_for(i)
            if msgs:
                self._on_bus(i, msgs, t, sensors, act)
        start = len(feed)
        if joined and frames.shared:
            feed.extend((m.cell, m.org_id, m.sender) for m in frames.shared)  # type: ignore[misc]
            for i in self._busy:  # woken as by _only_mapped (a member woken needlessly runs
                brain = modules[i]  # a full tick, to the same outcome)
                if brain.asleep:
                    brain.asleep = False
                if brain.repeat is not None:
                    brain.repeat = None
        for i in eager:
            brain = modules.get(i)
            if brain is None:
                continue  # a docked recruit: its frames wait for its WELCOME (early_bus)
            if fed[i]:
                brain.members.skip(start, len(feed))
            else:
                brain.members.follow(feed, i)
                fed[i] = True

    def _on_bus(
        self, i: int, msgs: list[BusMessage], t: float, sensors: SensorFrame, act: Actions
    ) -> None:
        for m in msgs:
            if m.kind == BusKind.WELCOME and i not in self.modules:
                self._welcome(i, m, t, sensors, act)
                for early in self.early_bus.pop(i, []):
                    self._on_bus(i, [early], t, sensors, act)
                continue
            if m.kind == BusKind.COMPLETE:
                self._finish(m.sender)
            brain = self.modules.get(i)
            if brain is None:
                if i in self.recruits and m.kind in (BusKind.JOINED, BusKind.LEFT):
                    self.early_bus.setdefault(i, []).append(m)
                continue
            if m.kind is BusKind.JOINED and _only_mapped(brain, m):
                continue
            fx = Effects()
            brain.on_bus(m, t, fx)
            self._apply(i, fx, act)
            self._module_state(brain)

    def _welcome(self, i: int, m: BusMessage, t: float, sensors: SensorFrame, act: Actions) -> None:
        """A docked recruit becomes an organism member."""
        assert m.org_id is not None and m.cell is not None and m.heading is not None
        recruit = self.recruits.pop(i, None)
        if recruit is not None:
            self._recruit_ended(recruit)
        x, y, phi = sensors.pose[i]
        # the parent's config: in a group each organism recruits its own way
        parent = self.modules.get(m.sender)
        cfg = parent.cfg if parent is not None else self.cfg
        brain = ModuleBrain(
            robot=i, org_id=m.org_id, cell=m.cell, heading=m.heading, cfg=cfg,
            pose=(float(x), float(y), float(phi)), parent=m.parent,
            members=m.cells,  # a map that shares the organism's facts (member_map)
        )  # fmt: skip
        brain.members[m.cell] = m.org_id
        self.add_module(brain)
        if cfg.recruit == "parallel":
            fx = Effects()
            brain.start_branch(m.branch, t, fx, dict(m.holds))
            self._apply(i, fx, act)
        self._module_state(brain)

    def _apply(self, i: int, fx: Effects, act: Actions) -> None:
        act.swarm.extend(fx.swarm)
        act.bus.extend(fx.bus)
        act.locks.extend(fx.locks)
        if fx.unlock:
            act.unlocks.append(i)
        for kind, text, level in fx.events:
            if kind == "finished":
                self._finish(i)
            act.events.append((i, kind, text, level))

    def _tick_members(self, t: float, sensors: SensorFrame, act: Actions) -> None:
        """The busy members' ticks, by robot id (idle members have nothing to do; a member's
        tick changes no other member). Most repeat their last tick (``_tick_module``)."""
        modules = self.modules
        for i in sorted(self._busy):
            brain = modules[i]
            if brain.asleep:
                continue
            again = brain.repeat
            if again is not None and t < again[0]:
                act.swarm.extend(again[1])
                continue
            self._tick_module(brain, t, sensors, act)

    def _tick_module(
        self, brain: ModuleBrain, t: float, sensors: SensorFrame, act: Actions
    ) -> None:
        if brain.asleep:
            return  # held quiet when last looked at, and nothing in it has changed since
        again = brain.repeat
        if again is not None and t < again[0]:
            # Nothing the last tick read has changed and none of its clocks has run out: the
            # same beacons, nothing else (``_module_state`` and a JOINED clear it).
            act.swarm.extend(again[1])
            return
        i = brain.robot
        if i in self.leavers:
            return
        if not brain.leaving and brain.held_quiet():
            # Every side held on modules not yet docked: nothing to do until the map or the
            # sessions change (``_module_state`` and a JOINED wake it).
            brain.asleep = True
            return
        fx = Effects()
        for side, sess in list(brain.sessions.items()):
            # The lock asked for in an earlier tick shows in this tick's docking sensors.
            if sess.phase == "locking" and sess.invitee is not None and sess.since < t:
                brain.confirm_lock(side, sess.invitee, bool(sensors.locked[i, side]), t, fx)
        # A leaver waits for its children's MSG-UnDocked: while it is docked it passes their
        # LEFT notices on over the bus, so the seed hears of every module gone (one that left
        # at its child's unlock missed the child's notice, and the seed waited forever).
        if (brain.leaving and not brain.children and not brain.is_seed
                and int(np.count_nonzero(sensors.locked[i])) <= 1):  # fmt: skip
            x, y, _ = sensors.pose[i]
            self.leavers[i] = Leaver(brain.parent, t, float(x), float(y))
            fx.unlock = True
            fx.events.append(("undocking", f"module {brain.org_id} leaves", "INFO"))
        else:
            brain.tick(t, fx)
        self._apply(i, fx, act)
        self._module_state(brain)
        if not brain.leaving:
            brain.repeat = (brain.steady_until(), fx.swarm)

    def _tick_leaver(self, i: int, t: float, sensors: SensorFrame, act: Actions) -> None:
        c = self.cfg
        lv = self.leavers[i]
        x, y, _ = sensors.pose[i]
        dropped = i in self.no_units
        waits = dropped or bool(self.modules[i].leave_reason)
        if waits and _way_out_closed(i, sensors):
            # A dropped module, or one leaving for a repair, whose way out (the cell behind
            # it) still holds a module waits there until that module has left.
            self.leavers[i] = Leaver(lv.parent, t, float(x), float(y))
            self.state[i] = State.DISASSEMBLY
            return
        moved = math.hypot(x - lv.x0, y - lv.y0) >= c.leave_distance
        # A dropped module backs on until it can turn (no module next to it): out of a lane.
        gone = moved and (not dropped or float(sensors.module_dist[i]) > _TURN_CLEAR)
        late = t - lv.t0 > c.leave_distance / c.leave_speed + (_DROP_LATE if dropped else 2.0)
        if gone or late:
            del self.leavers[i]
            brain = self.modules.pop(i)
            self._busy.discard(i)
            self.fed[i] = False
            act.swarm.append(
                SwarmMessage(
                    Kind.UNDOCKED,
                    i,
                    (float(x), float(y)),
                    c.comm_range,
                    to=lv.parent,
                    org_id=brain.org_id,
                )
            )
            act.events.append((i, "undocked", f"module {brain.org_id} left", "INFO"))
            if brain.leave_reason:
                self.repair_left[brain.leave_reason] += 1
            self.state[i] = State.FLOCKING
            return
        self.state[i] = State.DISASSEMBLY
        act.v[i] = -c.leave_speed  # the front faces the parent: back away from it
        act.w[i] = 0.0


#: A module surface this far from a robot's centre lets it turn in place (the turning disc
#: reaches 0.707 from the centre).
_TURN_CLEAR = 0.75
#: How much longer than a plain leaver a dropped module may back along a lane [s].
_DROP_LATE = 8.0


def _only_mapped(brain: ModuleBrain, m: BusMessage) -> bool:
    """A JOINED notice that only enters the new module in ``brain``'s map (what
    ``brain.on_bus`` does with it when no repair is under way: no effects, no session or
    state changes, so nothing after it to apply): entered, True. Every member hears every
    JOINED, the organism's most frequent bus frame."""
    if m.cell is None or m.org_id is None or brain.vacancies or brain.regrow:
        return False
    brain.members[m.cell] = m.org_id
    if brain.asleep:
        brain.asleep = False  # its held sides look at the map again
    if brain.repeat is not None:
        brain.repeat = None  # its beacons carry the map
    return True


def _way_out_closed(i: int, sensors: SensorFrame) -> bool:
    """Robot i's range sensor reports a docked module in the cell right behind it."""
    if sensors.modules is None:
        return False
    points = sensors.modules(i, 1.6)
    if not len(points):
        return False
    x, y, phi = sensors.pose[i]
    bx, by = x - math.cos(phi), y - math.sin(phi)
    return bool(np.any(np.hypot(points[:, 0] - bx, points[:, 1] - by) < 0.5))
