"""A recruit's Docking: face the docking side, drive in along its normal, wait for the lock,
back off and dock again when the units do not lock.

Docking is the one state without Recover (thesis): bumps are ignored there; only the approach
time-out ends it. ``DockingApproach`` is that part of ``RecruitBrain``.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from shapec.formers.dam.geometry import to_robot_frame
from shapec.formers.dam.recruit_sensing import RecruitSensing
from shapec.formers.dam.steering import Steering, Step, clip
from shapec.lattice import Pose, wrap


class DockingApproach(RecruitSensing, Steering):
    """Docking of the approach (the fields are the recruit's)."""

    path: np.ndarray | None
    replans: int
    ready_since: float
    dock_tries: int
    locked_now: bool
    gave_way_at: float

    def _face(self, t: float, pose: Pose, scan: Callable[[float], np.ndarray]) -> Step:
        target = self.beacon.dock[2]
        err = wrap(target - pose[2])
        if abs(err) < self.cfg.dock_angle_tolerance * 0.5:
            self._goto("drive_in", t)
            return self._drive_in(t, pose, scan)
        return Step(0.0, self._turn_to(pose[2], target))

    def _drive_in(self, t: float, pose: Pose, scan: Callable[[float], np.ndarray]) -> Step:
        c = self.cfg
        dx, dy, dphi = self.beacon.dock
        along, lateral = to_robot_frame(pose, dx, dy)
        err = wrap(dphi - pose[2])
        close = abs(lateral) <= c.dock_tolerance and abs(err) <= c.dock_angle_tolerance
        if close and abs(along) <= c.dock_tolerance:
            self._goto("wait_lock", t)
            self.ready_since = t
            return Step(0.0, 0.0, "ready")
        if c.approach == "pcontrol":  # the thesis' controller, as calibrated
            gain, top = 1.5, c.align_speed
        else:
            if self._robot_in_slot(pose, scan, along):
                return self._give_way(t)
            self.gave_way_at = -1.0
            gain, top = c.dock_gain, c.dock_speed
        v = clip(gain * along, -top, top)
        if abs(v) < 0.15:
            v = math.copysign(0.15, along)
        w = self._turn_to(pose[2], dphi) + c.gain_w * lateral * (1.0 if along > 0 else -1.0)
        return Step(*self._limit(v, w))

    def _robot_in_slot(
        self, pose: Pose, scan: Callable[[float], np.ndarray], along: float
    ) -> bool:
        """se2/ompl: a free robot stands ahead between the recruit and its docking pose (or on
        it), where driving in would push it: bumps are ignored in Docking, and a square
        pushed into a notch sideways can neither turn nor drive out (block 40 x 40, seed 0: a
        recruit drove a robot into the notch it was called to; 60 recruits failed on it)."""
        sensed = scan(along + 1.5)
        if not len(sensed):
            return False
        # Only the robots in the slot are told apart from the organism's modules (each
        # robot's test is its own: the answer is that of testing every robot in range).
        # A handful of robots: Python floats, numpy's element-wise operations one by one.
        c, s = math.cos(pose[2]), math.sin(pose[2])
        x, y, reach = float(pose[0]), float(pose[1]), along + 0.5
        ahead = []
        for k, (rx, ry) in enumerate(sensed.tolist()):
            dx, dy = rx - x, ry - y
            fx, fy = dx * c + dy * s, -dx * s + dy * c
            if fx > 0.0 and fx < reach and abs(fy) < 0.9:
                ahead.append(k)
        if not ahead:
            return False
        return bool(len(self._free(sensed[ahead], *self._organism(along + 1.5))))

    def _give_way(self, t: float) -> Step:
        """Stand still while a free robot is in the slot ahead; after ``stall_time`` back out
        and plan again (a replan), leaving it room to go."""
        c = self.cfg
        if self.gave_way_at < 0.0:
            self.gave_way_at = t
        if t - self.gave_way_at < c.stall_time:
            return Step(0.0, 0.0)
        self.gave_way_at = -1.0
        self.replans += 1
        if self.replans > c.max_replans:
            return Step(0.0, 0.0, "fail", "blocked: a robot in the docking slot")
        self.path = None
        self._goto("follow", t)
        return Step(0.0, 0.0)

    def _wait_lock(self, t: float, pose: Pose, scan: Callable[[float], np.ndarray]) -> Step:
        if self.locked_now:
            # Fixed to the organism: the welcome comes over the acknowledged bus.
            return Step(0.0, 0.0)
        if t - self.ready_since > self.cfg.lock_wait:
            # Not locked (an imprecise docking, or MSG-DockingReady lost): back off, dock again.
            if self.dock_tries >= self.cfg.dock_retries:
                return Step(0.0, 0.0, "fail", "docking units did not lock")
            self.dock_tries += 1
            self._goto("back_off", t)
            return self._back_off(t, pose, scan)
        return Step(0.0, 0.0)

    def _back_off(self, t: float, pose: Pose, scan: Callable[[float], np.ndarray]) -> Step:
        """Reverse out of the docking slot, then face and drive in again."""
        c = self.cfg
        dx, dy, _ = self.beacon.dock
        if math.hypot(dx - pose[0], dy - pose[1]) >= 0.4 or t - self.phase_since > 2.0:
            self._goto("face", t)
            return Step(0.0, 0.0)
        return Step(-0.5 * c.align_speed, 0.0)
