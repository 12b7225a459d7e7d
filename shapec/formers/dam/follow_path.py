"""Following a planned approach path: turn in place towards the next vertex, drive straight to
it (a carrot on the segment pulls the robot back onto the line), and at the pre-dock vertex
face the docking side. ``PathFollowing`` is that part of ``RecruitBrain``.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from shapec.formers.dam.geometry import to_robot_frame
from shapec.formers.dam.messages import Beacon
from shapec.formers.dam.steering import TURN_GAIN, Steering, Step, clip
from shapec.lattice import Pose, wrap


class PathFollowing(Steering):
    """The vertex follower of the planned approach (the fields are the recruit's)."""

    beacon: Beacon
    path: np.ndarray | None
    vertex: int
    predock: int
    _listed: tuple[np.ndarray | None, list[list[float]]]

    def _vertices(self) -> list[list[float]]:
        """The path's vertices as Python floats (listed once per path)."""
        if self._listed[0] is not self.path:
            assert self.path is not None
            self._listed = (self.path, self.path.tolist())
        return self._listed[1]

    def _start_vertices(self) -> None:
        """Drive to vertex 1 first; the pre-dock vertex is where the last segment (along
        the docking heading) starts, or the goal itself when the square can turn there."""
        assert self.path is not None
        self.vertex = 1
        gphi = self.beacon.goal[2]
        n = len(self.path)
        self.predock = n - 1
        if n >= 2:
            d = self.path[-1] - self.path[-2]
            if abs(wrap(math.atan2(d[1], d[0]) - gphi)) < 1e-3 or self._on_final_line(n - 2):
                self.predock = n - 2

    def _on_final_line(self, k: int) -> bool:
        """Path vertex ``k`` lies on the docking side's normal line, facing it, within the
        docking tolerance (a replan from a pose just off the line): the rest is Docking."""
        assert self.path is not None
        gx, gy, gphi = self.beacon.goal
        along, lateral = to_robot_frame((gx, gy, gphi), *self.path[k])
        return along < 0 and abs(lateral) <= self.cfg.dock_tolerance

    def _drive_vertices(self, t: float, pose: Pose, scan: Callable[[float], np.ndarray]) -> Step:
        """Turn in place towards the next vertex, drive straight to it; at the pre-dock
        vertex face the docking side and drive in (Docking)."""
        c = self.cfg
        assert self.path is not None
        if self.vertex > self.predock or len(self.path) < 2:
            self._goto("face", t)
            return self._face(t, pose, scan)
        # Python floats, the numpy expressions' operations one by one (the 2-vector dot is
        # numpy's plain x * u0 + y * u1): a tick's handful of numbers costs no array calls.
        (ax, ay), (bx, by) = self._vertices()[self.vertex - 1 : self.vertex + 1]
        sx, sy = bx - ax, by - ay
        length = math.hypot(sx, sy)
        px, py = float(pose[0]), float(pose[1])
        if length < 1e-9:
            self.vertex += 1
            return Step(0.0, 0.0)
        ux, uy = sx / length, sy / length
        along = (px - ax) * ux + (py - ay) * uy
        remaining = length - along
        if remaining < c.vertex_tolerance or math.hypot(bx - px, by - py) < c.vertex_tolerance:
            self.vertex += 1
            return Step(0.0, 0.0)
        # Aim at a point a little ahead on the segment: it pulls the robot back onto the line.
        reach = min(length, max(along, 0.0) + c.carrot_ahead)
        carrot = (ax + ux * reach, ay + uy * reach)
        fx, fy = to_robot_frame(pose, carrot[0], carrot[1])
        bearing = math.atan2(fy, fx)
        if self.vertex == 1 and abs(wrap(bearing + math.pi)) < c.drive_heading_tolerance:
            # The first segment straight behind: a start too cramped to turn backs out.
            v = -clip(1.5 * remaining, 0.25, c.align_speed)
            return Step(*self._limit(v, TURN_GAIN * wrap(bearing + math.pi)))
        if abs(bearing) > c.drive_heading_tolerance:
            return Step(0.0, self._turn_to(0.0, bearing))
        v = clip(1.5 * remaining, 0.25, c.follow_speed)
        return Step(*self._limit(v, TURN_GAIN * bearing))
