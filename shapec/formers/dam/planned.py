"""The planned approach (``se2``, ``ompl``): plan in SE2 for the square footprint around the
organism and the robots the recruit senses, follow the vertices (turn in place, drive
straight: ``shapec.formers.dam.follow_path``), replan when blocked (a bump, a sensed robot on
the path ahead, no progress, or with a sensed map a newly sensed obstacle), give up after
``max_replans`` bumps or failed plans.

``PlannedApproach`` is that part of ``RecruitBrain``.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from shapec.formers.dam.follow_path import PathFollowing
from shapec.formers.dam.planners import Planner
from shapec.formers.dam.recruit_sensing import RecruitSensing
from shapec.formers.dam.steering import Step
from shapec.lattice import Pose, wrap


class PlannedApproach(RecruitSensing, PathFollowing):
    """LocateBeacon along a planned path (the fields are the recruit's)."""

    planner: Planner | None
    replans: int
    last_plan: float
    plan_failures: int
    waited: float
    queries: int
    vertex: int
    predock: int
    moved_at: tuple[float, float, float, float] | None
    map_replans: int
    _open_memo: tuple[object, ...]

    def map_changed(self) -> None:
        """Sensed map: the robot has sensed a static obstacle it did not know. A path planned
        without it is dropped and planned again (at the next replan slot; not a failed plan)."""
        if self.path is not None and self.phase == "follow":
            self.path = None
            self.map_replans += 1

    def _watch_progress(self, t: float, pose: Pose, step: Step) -> Step:
        """se2: a recruit told to move that has not moved for ``stall_time`` (a square wedged
        against a module cannot turn) is blocked: it counts as a replan and plans again. This
        covers the turn to the docking side at the pre-dock vertex too: a module that docked
        beside that vertex after the plan was made leaves no room to turn there, and the
        recruit used to turn against it until the approach timed out (60 s); and the drive in:
        a recruit brushed sideways on its way in ends at the docking face off the docking
        line, where pushing on cannot mend it (the word's seed 0 lost two 60 s approaches)."""
        c = self.cfg
        ref = self.moved_at
        if (
            ref is None
            or math.hypot(pose[0] - ref[1], pose[1] - ref[2]) > 0.05
            or abs(wrap(pose[2] - ref[3])) > 0.05
            or (step.v == 0.0 and step.w == 0.0)
        ):
            self.moved_at = (t, pose[0], pose[1], pose[2])
            return step
        if t - ref[0] < c.stall_time:
            return step
        self.moved_at = None
        self.replans += 1
        if self.replans > c.max_replans:
            return Step(0.0, 0.0, "fail", "blocked: wedged")
        self.path = None
        self._goto("follow", t)
        return Step(0.0, 0.0)

    def _plan(
        self, t: float, pose: Pose, scan: Callable[[float], np.ndarray]
    ) -> tuple[np.ndarray | None, np.ndarray, np.ndarray]:
        """A path to the beacon's goal around what the recruit senses; also the organism
        cells and the free robots it planned around."""
        c = self.cfg
        self.last_plan = t
        self.queries += 1
        cells, rows = self._organism(c.sense_range)
        others = self._free(scan(c.sense_range), cells, rows)
        return self._query(pose, cells, others if len(others) else None), cells, others

    def _query(
        self, pose: Pose, cells: np.ndarray, robots: np.ndarray | None
    ) -> np.ndarray | None:
        """The planner's path from ``pose`` to the beacon's goal around the organism cells
        ``cells`` and the robots ``robots`` (None: none)."""
        assert self.planner is not None
        gx, gy, gphi = self.beacon.goal
        return self.planner.plan(
            (pose[0], pose[1], wrap(pose[2])),
            (gx, gy, wrap(gphi)),
            blocked_cells=cells,
            robots=robots,
        )

    def _robots_in_the_way(self, pose: Pose, cells: np.ndarray, others: np.ndarray) -> bool:
        """The plan around ``cells`` and ``others`` failed because of the robots the recruit
        senses, not the organism: the same query without them finds a path. Robots move on
        (a neighbour's recruit docking, a Flocking robot passing), so such failures are
        waited out, up to ``robot_wait`` in all (two recruits can block each other), before
        they count. A goal the organism closes in counts at once."""
        assert self.planner is not None
        status = getattr(self.planner, "last_status", None)
        if getattr(status, "name", "") not in ("GOAL_BLOCKED", "UNREACHABLE"):
            return False
        if not len(others):
            return False
        # A recruit waiting for robots to move on stands still: its query without them is
        # the last one again (same pose, same organism cells, same static map) half the time.
        key = (pose[0], pose[1], pose[2], getattr(self.planner, "known", None))
        memo = self._open_memo
        if memo and memo[0] == key and memo[1] is cells:
            found = bool(memo[2])
        else:
            found = self._query(pose, cells, None) is not None
            self._open_memo = (key, cells, found)
        self.planner.last_status = status  # type: ignore[attr-defined]
        return found

    def _follow(self, t: float, pose: Pose, scan: Callable[[float], np.ndarray]) -> Step:
        c = self.cfg
        planned = None
        if self.path is None or (
            t - self.last_plan >= c.replan_interval and self._blocked_ahead(pose, scan)
        ):
            if t - self.last_plan < c.replan_interval:
                return Step(0.0, 0.0)
            # A robot crossing the path ahead only costs a replan; bumps and failed plans
            # count towards max_replans, and the approach time-out bounds it.
            path, cells, others = self._plan(t, pose, scan)
            if path is None:
                if self.waited < c.robot_wait and self._robots_in_the_way(pose, cells, others):
                    self.waited += c.replan_interval
                else:
                    self.plan_failures += 1
                self.path = None
                if self.plan_failures > c.max_replans:
                    status = getattr(self.planner, "last_status", None)
                    why = getattr(status, "name", "none").lower()
                    return Step(0.0, 0.0, "fail", f"no approach path ({why})")
                return Step(0.0, 0.0)
            self.path = np.asarray(path, dtype=float)
            planned = self.path
            self._start_vertices()
        assert self.path is not None
        step = self._drive_vertices(t, pose, scan)
        step.planned = planned
        return step
