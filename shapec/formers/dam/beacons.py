"""A module's beacon: the recruitment message of a side, relayed and called wide when nobody
answers.

``Beacons`` is that part of ``ModuleBrain``. A beacon carries the side's face, normal, approach
goal and docking pose, the new module's cell and heading, and the organism's module centres
(the map the module knows): all a recruit knows of the organism. Messages are immutable: a
session keeps the last one and sends it again while nothing it tells has changed.
"""

from __future__ import annotations

import dataclasses

from shapec.formers.dam.config import DamConfig
from shapec.formers.dam.geometry import side_geometry
from shapec.formers.dam.membership import MemberMap
from shapec.formers.dam.messages import Beacon, Kind, SwarmMessage
from shapec.formers.dam.relay import Box, mouth_in, outside
from shapec.formers.dam.session import ENGAGED, INVITED, LOCKING, Effects, Session
from shapec.lattice import Cell, child_pose


class Beacons:
    """The beacon messages of a ``ModuleBrain`` (the fields are the brain's)."""

    robot: int
    cfg: DamConfig
    cell: Cell
    heading: int
    pose: tuple[float, float, float]
    members: MemberMap
    sessions: dict[int, Session]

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
        found = self._mouth(sess, beacon.beacon.cell)
        if found is None:
            return None
        x, y = self.pose[0] + found[0] - self.cell[0], self.pose[1] + found[1] - self.cell[1]
        return dataclasses.replace(beacon, origin=(x, y), relayed=True)

    def _mouth(self, sess: Session, cell: Cell) -> Cell | None:
        """``relay.mouth`` of the map from ``cell``: the last one found while the map has
        only gained cells outside the box that search looked at (each JOINED changes the
        map; few of them land near a pocket)."""
        members = self.members
        size, rewrites = len(members), members.rewrites
        memo = sess.mouth
        if memo and memo[0] is members and memo[2] == rewrites and memo[3] == cell:
            old = memo[1]
            assert isinstance(old, int)
            box: Box = memo[5]  # type: ignore[assignment]
            if old == size or outside(members.cells_from(old), box):
                sess.mouth = (members, size, rewrites, cell, memo[4], box)
                return memo[4]  # type: ignore[return-value]
        found, box = mouth_in(members, cell)
        sess.mouth = (members, size, rewrites, cell, found, box)
        return found

    def beacon_target(self) -> tuple[float, float] | None:
        """The approach goal of the first engaged session (the thesis' black cross)."""
        for sess in self.sessions.values():
            if sess.phase in (ENGAGED, LOCKING, INVITED):
                _, _, goal, _ = side_geometry(
                    self.pose[0], self.pose[1], self.heading, sess.side, self.cfg.approach_gap
                )
                return goal[0], goal[1]
        return None
