"""Running a module's recruitment sessions: candidates, invitations, holds and time-outs.

``Calling`` is that part of ``ModuleBrain``: each tick it moves every session through its
phases (``shapec.formers.dam.session``), answers the recruits' messages (MSG-Candidate,
MSG-InRange, MSG-Restart, MSG-DockingReady) and puts the beacon on
(``shapec.formers.dam.beacons``) while a side calls or an invitation is open.
"""

from __future__ import annotations

import math
from collections.abc import Callable

from shapec.formers.dam.config import DamConfig
from shapec.formers.dam.holds import binds
from shapec.formers.dam.messages import Kind, SwarmMessage
from shapec.formers.dam.session import (
    CALLING,
    ENGAGED,
    HELD,
    INVITED,
    LOCKING,
    UNENGAGED,
    WAITING,
    Effects,
    Session,
)
from shapec.lattice import Cell, child_pose


class Calling:
    """The session logic of a ``ModuleBrain`` (the fields are the brain's)."""

    robot: int
    cfg: DamConfig
    cell: Cell
    heading: int
    pose: tuple[float, float, float]
    members: dict[Cell, int]
    sessions: dict[int, Session]
    attempts: int
    # self-repair (shapec.formers.dam.repair): a repair session waits for its way to clear
    repair_held: Callable[[Session, float, Effects], bool]
    #: ``held_quiet`` was true at the last tick and neither the sessions nor the map changed
    #: since (the member's ticks skip it; ``Organism._module_state`` and a JOINED clear it)
    asleep: bool = False
    #: What a tick sends while nothing changes: (the time until which it stays so, the swarm
    #: messages of the last tick; ``steady_until``). None: the next tick runs in full.
    repeat: tuple[float, list[SwarmMessage]] | None = None

    def held_quiet(self) -> bool:
        """Every session is held on modules still missing from the organism map (and none is a
        self-repair session, which more than the map holds): a tick would do nothing."""
        if not self.sessions:
            return False
        for sess in self.sessions.values():
            if sess.phase != HELD or sess.repair or not sess.waits or not self.missing(sess):
                return False
        return True

    def missing(self, sess: Session) -> list[int]:
        """The modules ``sess`` waits for that are not (or no longer) in the organism map (a
        lane pair's only while the module at its other cell is on the map)."""
        on_map = self._on_map
        return [w[0] for w in sess.waits if binds(w, on_map)]

    def _on_map(self, cell: Cell) -> bool:
        return self.members.get(cell, -1) >= 0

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

    def _fail(self, sess: Session, t: float, fx: Effects, why: str) -> None:
        fx.events.append(("restart", f"recruit on side {sess.letter} failed: {why}", "WARN"))
        sess.phase, sess.since, sess.invitee = WAITING, t, None
        sess.quiet_since = t
        sess.candidates.clear()
        sess.priority.clear()

    def tick(self, t: float, fx: Effects) -> None:
        """Run the recruitment sessions: beacons, invitations, time-outs."""
        c = self.cfg
        for sess in list(self.sessions.values()):
            if sess.repair and self.repair_held(sess, t, fx):
                continue
            if sess.waits:
                if sess.phase == HELD:
                    if self.missing(sess):
                        continue
                    sess.phase, sess.since = CALLING, t
                    done = ", ".join(str(w[0]) for w in sess.waits)
                    fx.events.append(("released", f"side {sess.letter} released: "
                                      f"module{'s' if len(sess.waits) > 1 else ''} {done} docked",
                                      "INFO"))  # fmt: skip
                elif sess.phase in UNENGAGED and self.missing(sess):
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

    def steady_until(self) -> float:
        """Until when a tick would repeat the last one's swarm messages and change nothing,
        the sessions as the last tick left them (and the map, the candidates, the docking
        units as they were): the first time one of ``tick``'s clocks may run out (a wait, an
        invitation, an approach, the relay, the wide call), less a margin (from then on a
        tick runs in full and compares exactly). -inf when the next tick may change
        something at any time (candidates to invite, a lock to confirm, a self-repair
        session). Every clock ``tick`` reads must be here."""
        c = self.cfg
        until = math.inf
        wide = c.wide_call_after > 0 and c.recruit == "sequential" and c.approach != "pcontrol"
        for sess in self.sessions.values():
            phase = sess.phase
            if sess.repair or phase == LOCKING:
                return -math.inf
            if phase == HELD:
                continue  # on modules missing from the map (else released): a JOINED wakes it
            if phase == WAITING:
                end = sess.since + c.recruit_wait
            elif phase == INVITED:
                end = sess.since + c.invite_timeout
            elif phase == ENGAGED:
                end = sess.since + c.approach_timeout + 2.0
            else:  # calling
                if sess.candidates:
                    return -math.inf
                end = math.inf
                if not sess.relayed and c.relay_after > 0:
                    end = sess.since + c.relay_after
                if not sess.wide and wide:
                    end = min(end, sess.since + c.wide_call_after)
            until = min(until, end)
        return until - _CLOCK_MARGIN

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


#: A tick this close before one of the sessions' clocks runs out runs in full [s] (ticks are
#: a control period apart; the clocks compare sums of such times).
_CLOCK_MARGIN = 1e-6
