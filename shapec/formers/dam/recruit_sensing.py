"""What a recruit senses of the organism and of the robots around it.

It knows the organism's module centres from the beacon (the recruiter's map when it called);
its range sensor adds docked modules it sees that joined since (they answer with their own
IR, on the lattice of the beacon's cells), and reports the free robots, which it tells apart
from modules by their place. ``RecruitSensing`` is that part of ``RecruitBrain``. Where the
run's planners are compiled (big swarms) the path-ahead check's array steps run as the
compiled kernels of ``shapec.formers.dam.recruit_kernels`` (the same answers).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from types import ModuleType

import numpy as np

from shapec.formers.dam.config import DamConfig
from shapec.formers.dam.messages import Beacon
from shapec.formers.dam.planners import Planner
from shapec.lattice import Pose

#: Rows of an organism's cell array by lattice offset from its first cell.
Rows = dict[tuple[int, int], int]


class RecruitSensing:
    """The organism and free robots as one recruit senses them (the fields are the recruit's)."""

    cfg: DamConfig
    beacon: Beacon
    planner: Planner | None  # ``compiled``: the run's kernels are loaded (big swarms)
    path: np.ndarray | None
    sensed_modules: Callable[[float], np.ndarray] | None
    _known: tuple[object, np.ndarray, Rows]
    _seen: tuple[object, tuple[tuple[int, int], ...], np.ndarray, Rows]
    _samples: tuple[np.ndarray | None, np.ndarray]

    def _organism(self, radius: float) -> tuple[np.ndarray, Rows]:
        """(k, 2) centres of the organism's cells as the recruit knows them: the beacon's,
        and the docked modules its range sensor reports within ``radius`` (on the lattice of
        the beacon's cells: modules sit at exact lattice poses); and their rows by lattice
        offset from the first."""
        cells = self.beacon.organism
        if self._known[0] is not cells:
            org = np.asarray(cells, dtype=float).reshape(-1, 2)
            offsets = np.round(org - org[0]).astype(int).tolist() if len(org) else []
            rows: Rows = {}
            for r, (a, b) in enumerate(offsets):
                rows.setdefault((a, b), r)
            self._known = (cells, org, rows)
        _, org, rows = self._known
        if self.sensed_modules is None or not len(org):
            return org, rows
        seen = np.asarray(self.sensed_modules(radius), dtype=float).reshape(-1, 2)
        if not len(seen):
            return org, rows
        # A handful of robots in range: rounded one by one (Python's round is numpy's, half
        # to even) and each sensed offset looked up (``sensed - rows.keys()`` walks every
        # known cell).
        x0, y0 = org[0].tolist()
        sensed = {(round(x - x0), round(y - y0)) for x, y in seen.tolist()}
        new = tuple(sorted(o for o in sensed if o not in rows))
        if not new:
            return org, rows
        if self._seen[0] is not cells or self._seen[1] != new:
            more = np.concatenate([org, org[0] + np.asarray(new, dtype=float)])
            added = {o: len(org) + i for i, o in enumerate(new)}
            self._seen = (cells, new, more, {**rows, **added})
        return self._seen[2], self._seen[3]

    @staticmethod
    def _free(others: np.ndarray, org: np.ndarray, rows: Rows) -> np.ndarray:
        """The sensed robots that are not organism modules: robots overlapping the organism's
        squares ``org`` (``rows``: their rows by lattice offset from ``org[0]``) are modules
        (the planner has their cells already)."""
        if not len(others) or not len(org):
            return others
        # Cells lie on a unit lattice: a robot within 0.3 of a cell rounds to that cell's
        # offset, so only that cell is measured (the same test as against every cell).
        # A handful of robots: plain float arithmetic, the same operations one by one.
        x0, y0 = org[0].tolist()
        keep = []
        for x, y in others.tolist():
            r = rows.get((round(x - x0), round(y - y0)))
            keep.append(r is None or math.hypot(x - float(org[r, 0]), y - float(org[r, 1])) > 0.3)
        return others[np.array(keep, dtype=bool)]

    def _blocked_ahead(self, pose: Pose, scan: Callable[[float], np.ndarray]) -> bool:
        """A sensed free robot lies on the next part of the path (within path_clearance of
        it); the organism's modules do not block: the path was planned around their cells
        (a lane flush beside them passes at 1.0, inside path_clearance)."""
        if self.path is None or len(self.path) < 2:
            return False
        if self._samples[0] is not self.path:  # resampled once per path
            self._samples = (self.path, _resample(self.path, 0.25))
        pts = self._samples[1]
        kernels = _kernels() if getattr(self.planner, "compiled", False) else None
        if kernels is not None:  # big swarms: the same arithmetic, compiled
            ahead = kernels.path_ahead(pts, float(pose[0]), float(pose[1]))
        else:
            d0 = np.hypot(pts[:, 0] - pose[0], pts[:, 1] - pose[1])
            k = int(np.argmin(d0))
            ahead = pts[k : k + 12][d0[k : k + 12] > 0.6]  # their distances are d0's
        if not len(ahead):
            return False
        # Only the sensed robots near the path ahead can block it: they alone are told apart
        # from the organism's modules (each robot's test is its own, so the answer is that
        # of testing every robot in range).
        sensed = scan(4.0)
        if not len(sensed):
            return False
        if kernels is not None:  # the close robots' indices: the same rows
            close = kernels.near_path(ahead, sensed, self.cfg.path_clearance)
            if not len(close):
                return False
        else:
            d = np.hypot(ahead[:, None, 0] - sensed[None, :, 0],
                         ahead[:, None, 1] - sensed[None, :, 1])  # fmt: skip
            close = d.min(axis=0) < self.cfg.path_clearance
            if not close.any():
                return False
        return bool(len(self._free(sensed[close], *self._organism(4.0))))


def _kernels() -> ModuleType:
    """``shapec.formers.dam.recruit_kernels`` (numba: imported where the planners are
    compiled, big swarms; once a process)."""
    global _KERNELS
    if _KERNELS is None:
        from shapec.formers.dam import recruit_kernels

        _KERNELS = recruit_kernels
    return _KERNELS


_KERNELS: ModuleType | None = None


def _resample(path: np.ndarray, step: float) -> np.ndarray:
    """Points every ``step`` along a polyline (its vertices included at the ends)."""
    seg = np.diff(path, axis=0)
    length = np.hypot(seg[:, 0], seg[:, 1])
    s = np.concatenate([[0.0], np.cumsum(length)])
    if s[-1] <= 0:
        return path[:1].copy()
    q = np.arange(0.0, s[-1], step)
    q = np.append(q, s[-1])
    return np.stack([np.interp(q, s, path[:, 0]), np.interp(q, s, path[:, 1])], axis=1)
