"""Free robots hearing the swarm: a Flocking robot answers MSG-Candidate to the beacon it
senses nearest, becomes a recruit when invited (a ``RecruitBrain``: LocateBeacon, Alignment,
Docking) and turns away on MSG-Expelling. ``FreeRobots`` is that part of ``SwarmController``.
"""

from __future__ import annotations

import math

import numpy as np

from shapec.formers.dam.config import DamConfig
from shapec.formers.dam.fsm import Actions, SensorFrame, State, own_xy
from shapec.formers.dam.messages import Kind, SwarmMessage
from shapec.formers.dam.recruit import RecruitBrain
from shapec.lattice import wrap


class FreeRobots:
    """The Flocking robots' messages in a ``SwarmController`` (the fields are its)."""

    cfg: DamConfig
    state: np.ndarray
    recover_dir: np.ndarray
    recover_t0: np.ndarray
    priority: np.ndarray
    recruits: dict[int, RecruitBrain]
    recruit_attempts: int

    def _free_heard(
        self, i: int, msgs: list[SwarmMessage], t: float, sensors: SensorFrame, act: Actions
    ) -> None:
        """Flocking robot i's messages: an invitation, MSG-Expelling, or beacons to answer."""
        invites = [m for m in msgs if m.kind == Kind.RECRUITMENT and m.to == i]
        if invites:
            m = min(invites, key=lambda m: (m.sender, m.side or 0))
            assert m.beacon is not None
            self.recruits[i] = RecruitBrain(i, m.beacon, self.cfg, t, self._robot_planner(i))
            self.state[i] = State.LOCATE_BEACON
            self.recruit_attempts += 1
            act.swarm.append(
                SwarmMessage(Kind.IN_RANGE, i, own_xy(sensors, i), self.cfg.comm_range,
                             recruiter=m.sender, side=m.beacon.side)
            )  # fmt: skip
            act.events.append((i, "recruit", f"robot {i} recruited by {m.sender}", "INFO"))
            return
        expel = [m for m in msgs if m.kind == Kind.EXPELLING]
        if expel:
            x, y, phi = sensors.pose[i]
            ox, oy = expel[0].origin
            bearing = wrap(math.atan2(oy - y, ox - x) - phi)
            self.state[i] = State.RECOVER
            self.recover_dir[i] = -1.0 if bearing >= 0 else 1.0
            self.recover_t0[i] = t
            return
        beacons = [m for m in msgs if m.kind == Kind.RECRUITMENT and m.to is None]
        if beacons:
            x, y = sensors.pose[i, 0], sensors.pose[i, 1]

            def heard(m: SwarmMessage) -> tuple[float, int]:
                bx, by, _ = sensors.beacon_pose(i, m.origin)  # range as the receiver senses it
                return math.hypot(m.origin[0] - bx, m.origin[1] - by), m.sender

            m = min(beacons, key=heard)
            act.swarm.append(
                SwarmMessage(Kind.CANDIDATE, i, (x, y), self.cfg.comm_range, to=m.sender,
                             recruiter=m.sender, side=m.beacon.side if m.beacon else None,
                             priority=float(self.priority[i]))
            )  # fmt: skip
