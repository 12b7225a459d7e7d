"""Recruits approaching: each recruit's tick fuses its beacon fixes with its odometry, tells
its own planner what it has sensed, runs its brain (``RecruitBrain``) and sends
MSG-DockingReady or, when it gives up, MSG-Restart; its recruiter's abort ends it.
``Recruiting`` is that part of ``SwarmController`` (free robots becoming recruits:
``shapec.formers.dam.free_robots``).
"""

from __future__ import annotations

from collections import Counter

import numpy as np

from shapec.formers.dam.beacon_fix import BeaconFix
from shapec.formers.dam.config import DamConfig
from shapec.formers.dam.fsm import ALIGNMENT, RECOVER, Actions, SensorFrame, State, own_xy
from shapec.formers.dam.messages import BusMessage, Kind, SwarmMessage
from shapec.formers.dam.planners import PlannerBank, RobotPlanner
from shapec.formers.dam.recruit import DOCK_PHASES, RecruitBrain
from shapec.formers.dam.streams import Streams
from shapec.lattice import Cell


class Recruiting:
    """The free robots' and recruits' part of a ``SwarmController`` (the fields are its)."""

    cfg: DamConfig
    streams: Streams
    bank: PlannerBank | None
    robot_planners: dict[int, RobotPlanner]
    seen_obstacles: np.ndarray | None
    recruit_totals: Counter[str]
    state: np.ndarray
    recover_dir: np.ndarray
    recover_t0: np.ndarray
    reverse_until: np.ndarray
    priority: np.ndarray
    recruits: dict[int, RecruitBrain]
    fixes: dict[int, tuple[RecruitBrain, BeaconFix]]
    early_bus: dict[int, list[BusMessage]]
    give_ups: dict[Cell, Counter[str]]
    recruit_attempts: int
    failed_recruits: int

    def _recruit_heard(
        self, i: int, msgs: list[SwarmMessage], t: float, sensors: SensorFrame, act: Actions
    ) -> None:
        """Recruit i's messages: its recruiter's abort, or an invitation repeated."""
        brain_r = self.recruits[i]
        b = brain_r.beacon
        for m in msgs:
            if m.kind == Kind.RESTART and m.to == i and m.recruiter == b.recruiter:
                self._recruit_failed(i, t, "recruiter aborted", act, tell=False)
                return
        # Invitations still coming two ticks after the answer: it was lost on the way.
        if t - brain_r.t_start > 1.5 * self.cfg.control_period and any(
            m.kind == Kind.RECRUITMENT
            and m.to == i
            and m.sender == b.recruiter
            and m.beacon is not None
            and m.beacon.side == b.side
            for m in msgs
        ):
            act.swarm.append(
                SwarmMessage(
                    Kind.IN_RANGE,
                    i,
                    own_xy(sensors, i),
                    self.cfg.comm_range,
                    recruiter=b.recruiter,
                    side=b.side,
                )
            )

    def _tick_recruit(self, i: int, t: float, sensors: SensorFrame, act: Actions) -> None:
        brain = self.recruits[i]
        bumped = bool(sensors.bumped[i])
        if bumped and brain.fsm_state != "DOCKING":
            # The thesis' proposed lock breaker: a collision on the way (LocateBeacon and its
            # Alignment end) lowers the robot's priority for later invitations, by one step
            # per control tick in contact.
            self.priority[i] -= self.cfg.priority_drop
        held = self.fixes.get(i)
        if held is None or held[0] is not brain:  # a new recruitment: a new estimate
            fix = BeaconFix.for_period(self.cfg.control_period, self.cfg.beacon_filter)
            held = self.fixes[i] = (brain, fix)
        own = sensors.pose[i]
        pose = held[1].update((float(own[0]), float(own[1]), float(own[2])),
                              sensors.beacon_pose(i, brain.beacon.point))  # fmt: skip
        mine = self.robot_planners.get(i)
        seen = self.seen_obstacles
        if mine is not None and seen is not None and mine.learn(seen[i]):
            brain.map_changed()
        modules = sensors.modules
        step = brain.tick(t, pose, bumped, lambda r: sensors.scan(i, r),
                          locked=bool(sensors.locked[i, 0]),
                          bump_bearing=float(sensors.bump_bearing[i]),
                          modules=None if modules is None else lambda r: modules(i, r))  # fmt: skip
        if step.planned is not None:
            act.planned.append((i, step.planned))
        if step.outcome == "fail":
            self._recruit_failed(i, t, step.reason, act, tell=True)
            return
        act.v[i], act.w[i] = step.v, step.w
        self.state[i] = _STATE_OF[brain.fsm_state]
        b = brain.beacon
        if step.outcome == "ready":
            act.swarm.append(
                SwarmMessage(Kind.DOCKING_READY, i, pose[:2], self.cfg.comm_range,
                             to=b.recruiter, recruiter=b.recruiter, side=b.side)
            )  # fmt: skip
        elif self.state[i] == ALIGNMENT:
            act.swarm.append(SwarmMessage(Kind.EXPELLING, i, pose[:2], self.cfg.expel_range))

    def _robot_planner(self, i: int) -> RobotPlanner | None:
        """Robot i's own planning state (None without a planned approach)."""
        if self.bank is None:
            return None
        mine = self.robot_planners.get(i)
        if mine is None:
            sensed = self.cfg.map_knowledge == "sensed"
            mine = self.robot_planners[i] = RobotPlanner(self.bank, sensed)
        if self.seen_obstacles is not None:
            mine.learn(self.seen_obstacles[i])
        return mine

    def _recruit_ended(self, brain: RecruitBrain) -> None:
        """Sum what a recruitment did (docked or given up), and forget its beacon fix: the
        (brain, fix) pair would keep the brain alive, and with it its beacon's organism and
        the sensor frame of its last tick, for every robot ever recruited."""
        self.fixes.pop(brain.robot, None)
        totals = self.recruit_totals
        totals["replans"] += brain.replans
        totals["map_replans"] += brain.map_replans
        totals["plan_failures"] += brain.plan_failures
        totals["queries"] += brain.queries

    def _recruit_failed(self, i: int, t: float, why: str, act: Actions, *, tell: bool) -> None:
        brain = self.recruits.pop(i)
        self._recruit_ended(brain)
        self.early_bus.pop(i, None)
        self.failed_recruits += 1
        self.give_ups.setdefault(brain.beacon.cell, Counter())[why] += 1
        if brain.phase in DOCK_PHASES:
            # Flush against the organism a square cannot turn: back out of the slot first.
            self.reverse_until[i] = t + 1.0
        b = brain.beacon
        if tell:
            act.swarm.append(
                SwarmMessage(Kind.RESTART, i, b.point, self.cfg.comm_range, to=b.recruiter,
                             recruiter=b.recruiter, side=b.side)
            )  # fmt: skip
        act.events.append((i, "collision", f"robot {i} restarts: {why}", "WARN"))
        self.state[i] = RECOVER
        self.recover_dir[i] = 1.0 if self.streams.rng(i).random() < 0.5 else -1.0
        self.recover_t0[i] = t


#: A recruit's FSM state by name (an Enum lookup by name costs a microsecond a tick).
_STATE_OF = {s.name: int(s) for s in State}
