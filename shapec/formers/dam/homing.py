"""Free robots that keep near the organism (``--param home_range=R``; 0, the default, is off).

*The problem:* late in a big organism's run the free robots are spread over an arena that
grows with the swarm (gear: 190 x 190 sizes around a 43 x 43 organism), and they avoid the
organism (a docked module ahead turns a Flocking robot away). Only about 3% of them are within
a beacon's range of any module, where an even spread would put 5%, and a calling side waits
for one to wander in (docs/dam.md, "Big organisms": "Who hears the late calls").

*The rule:* a free robot remembers the box of the organism's module centres as it learned them:
from its range sensor (a docked module within ``sense_range``: its centre joins the box), from
the beacons it hears (a beacon carries the organism's module centres: the box becomes theirs,
which also forgets modules that left), and from the free robots around it: once a second each
free robot broadcasts its box, and those within ``comm_range`` take the union. A Flocking
robot (not following a wall) farther than ``home_range`` from its box turns toward the box's
nearest point at up to ``max_turn``, instead of its random turn, and drives on at
``flock_speed`` (slower while it faces away), while its range sensor counts
fewer free robots within ``sense_range`` than half what ``arena_density`` would put there (the
count taken once a second): the edge of a crowd senses half a disc of it, so the free robots
gather near the organism at about the arena's density, not in a jam. Inside that band it
flocks as before. Robots that have learned nothing flock as before. Only in parallel
recruitment: a sequential organism (every thesis shape) is not changed by it. ``Homing`` is
that part of ``SwarmController``; with ``home_range`` 0 none of it runs.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.spatial import cKDTree

from shapec.formers.dam.config import DamConfig
from shapec.formers.dam.fsm import (
    DISASSEMBLY,
    FAILED,
    FLOCKING,
    IN_ORGANISM,
    RECRUITMENT,
    Actions,
    SensorFrame,
)
from shapec.formers.dam.messages import Kind, SwarmMessage
from shapec.lattice import wrap_array

#: Turn rate per radian of bearing error toward the box (rad/s per rad; capped by max_turn).
HOME_GAIN = 1.5
#: Beacon boxes kept by their organism tuple (the same tuple reaches many robots and ticks).
_BOX_CACHE = 64
#: Free robots tell each other their boxes this often [s].
SHARE_PERIOD = 1.0
#: States whose robot is docked or out of the swarm: it learns nothing.
_NOT_FREE = (IN_ORGANISM, RECRUITMENT, DISASSEMBLY, FAILED)


class Homing:
    """The free robots' memory of the organism and the turn back to it (the controller's)."""

    cfg: DamConfig
    n: int
    state: np.ndarray
    follow_until: np.ndarray
    modules: dict
    #: (N, 4) each robot's box of module centres (x0, y0, x1, y1); NaN: nothing learned.
    #: None: homing is off.
    home: np.ndarray | None = None
    _home_boxes: dict[int, tuple[object, np.ndarray]]
    _share_every: int
    _lonely: np.ndarray

    def _init_homing(self) -> None:
        # Parallel recruitment only: a sequential organism (every thesis shape) calls one side
        # at a time in a small arena, and its wide calls already reach the robots near it.
        if self.cfg.home_range > 0 and self.cfg.recruit == "parallel":
            self.home = np.full((self.n, 4), np.nan)
            self._home_boxes = {}
            self._share_every = max(1, round(SHARE_PERIOD / self.cfg.control_period))
            self._lonely = np.ones(self.n, dtype=bool)  # as counted at the last share

    def _homing(
        self,
        t: float,
        tick: int,
        sensors: SensorFrame,
        swarm_inbox: dict[int, list[SwarmMessage]],
        act: Actions,
    ) -> None:
        """Learn from this tick's sensors and beacons, then turn the Flocking robots outside
        their band back toward the organism (after Flocking and Recover set the commands)."""
        home = self.home
        assert home is not None
        self._learn_sensed(sensors, home)
        if tick % self._share_every == 0:
            self._share(sensors, home)
        for i, msgs in swarm_inbox.items():
            if i not in self.modules:
                for m in msgs:
                    if m.kind == Kind.RECRUITMENT and m.beacon is not None:
                        home[i] = self._beacon_box(m.beacon.organism)
        self._turn_home(t, sensors, home, act)

    def _learn_sensed(self, sensors: SensorFrame, home: np.ndarray) -> None:
        """Free robots with a module within ``sense_range`` add its centre to their box (the
        proximity reading is the module's surface, half a size before its centre)."""
        free = ~np.isin(self.state, _NOT_FREE)
        seen = free & (sensors.module_dist <= self.cfg.sense_range)
        idx = np.flatnonzero(seen)
        if not len(idx):
            return
        pose = sensors.pose[idx]
        reach = sensors.module_dist[idx] + 0.5
        ang = pose[:, 2] + sensors.module_bearing[idx]
        x = pose[:, 0] + reach * np.cos(ang)
        y = pose[:, 1] + reach * np.sin(ang)
        box = home[idx]
        box[:, 0] = np.fmin(box[:, 0], x)
        box[:, 1] = np.fmin(box[:, 1], y)
        box[:, 2] = np.fmax(box[:, 2], x)
        box[:, 3] = np.fmax(box[:, 3], y)
        home[idx] = box

    def _share(self, sensors: SensorFrame, home: np.ndarray) -> None:
        """Free robots within ``comm_range`` of each other take the union of their boxes (each
        broadcasts its box; one hop a round, from the boxes before the round); and each free
        robot counts the free robots its range sensor reaches (``_lonely``)."""
        c = self.cfg
        free = np.flatnonzero(~np.isin(self.state, _NOT_FREE))
        self._lonely[:] = False
        if len(free) < 2:
            self._lonely[free] = True
            return
        tree = cKDTree(sensors.pose[free, :2])
        around = tree.query_ball_point(sensors.pose[free, :2], c.sense_range, return_length=True)
        crowd = 0.5 * c.arena_density * math.pi * c.sense_range**2
        self._lonely[free] = around - 1 < crowd
        pairs = tree.query_pairs(c.comm_range, output_type="ndarray")
        if not len(pairs):
            return
        a, b = free[pairs[:, 0]], free[pairs[:, 1]]
        old = home.copy()
        for col, op in ((0, np.fmin), (1, np.fmin), (2, np.fmax), (3, np.fmax)):
            op.at(home[:, col], a, old[b, col])
            op.at(home[:, col], b, old[a, col])

    def _beacon_box(self, points: tuple[tuple[float, float], ...]) -> np.ndarray:
        """The box of a beacon's organism points (computed once per tuple)."""
        cache = self._home_boxes
        got = cache.get(id(points))
        if got is not None and got[0] is points:
            return got[1]
        xy = np.asarray(points, dtype=float).reshape(-1, 2)
        box = np.array([xy[:, 0].min(), xy[:, 1].min(), xy[:, 0].max(), xy[:, 1].max()])
        if len(cache) >= _BOX_CACHE:
            cache.clear()
        cache[id(points)] = (points, box)
        return box

    def _turn_home(self, t: float, sensors: SensorFrame, home: np.ndarray, act: Actions) -> None:
        """Flocking robots (not following a wall) farther than ``home_range`` from their box
        turn toward its nearest point."""
        c = self.cfg
        cand = (self.state == FLOCKING) & (self.follow_until <= t) & ~np.isnan(home[:, 0])
        cand &= self._lonely
        idx = np.flatnonzero(cand)
        if not len(idx):
            return
        pose = sensors.pose[idx]
        box = home[idx]
        tx = np.clip(pose[:, 0], box[:, 0], box[:, 2])
        ty = np.clip(pose[:, 1], box[:, 1], box[:, 3])
        dx, dy = tx - pose[:, 0], ty - pose[:, 1]
        far = np.hypot(dx, dy) > c.home_range
        if not far.any():
            return
        idx, dx, dy, phi = idx[far], dx[far], dy[far], pose[far, 2]
        err = wrap_array(np.arctan2(dy, dx) - phi)
        act.w[idx] = np.clip(HOME_GAIN * err, -c.max_turn, c.max_turn)
        # a robot facing away turns nearly in place first instead of driving off on a wide arc
        act.v[idx] = np.where(np.abs(err) > 0.5 * math.pi, 0.3 * c.flock_speed, c.flock_speed)
