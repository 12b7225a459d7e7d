"""The world's contact bookkeeping: who touched what in the last step, and the deepest overlap.

After each step the space's cached arbiters are read in one batch transfer (no
``space.on_collision`` callbacks, which would cost a Python call per contact per step). From
those rows, only when asked for: which robots were bumped, the mean contact normal of each, and
the contact pairs. Every step also keeps the record of the deepest penetration between a moving
robot and anything else (the validator's overlap check), net of the robots' rounded skins.
"""

from __future__ import annotations

import numpy as np
import pymunk
import pymunk.batch as pb

from shapec.sim.batch import Batch

_ARBITER_FIELDS = (
    pb.ArbiterFields.BODY_A_ID
    | pb.ArbiterFields.BODY_B_ID
    | pb.ArbiterFields.NORMAL
    | pb.ArbiterFields.CONTACT_COUNT
    | pb.ArbiterFields.DISTANCE_1
    | pb.ArbiterFields.DISTANCE_2
)


class Contacts:
    """The contacts of one space's robots (indexed 0..n-1 as the world adds them)."""

    def __init__(self, space: pymunk.Space, skin: float) -> None:
        self.skin = float(skin)
        self.n = 0
        self.max_overlap = 0.0
        self.max_overlap_time = 0.0
        self._arb = Batch(space, _ARBITER_FIELDS, "pmSpaceArbiterIteratorFuncBatched")
        self._rows: tuple[np.ndarray, np.ndarray] | None = None
        self._cache: dict[str, np.ndarray] | None = None
        self._sorted_ids = np.zeros(0, dtype=np.uintp)
        self._sorted_robot = np.zeros(0, dtype=np.intp)

    def forget(self, n: int) -> None:
        """The robot set changed (now ``n`` robots): no contacts until the next read."""
        self.n = n
        self._rows = None
        self._cache = None

    def relayout(self, robot_ids: np.ndarray) -> None:
        """The native body ids of robots 0..n-1 (they change when bodies change type)."""
        order = np.argsort(robot_ids)
        self._sorted_ids = robot_ids[order]
        self._sorted_robot = order.astype(np.intp)
        self.n = len(robot_ids)

    def read(self, docked: np.ndarray, time: float) -> None:
        """Keep this step's contact rows and track the deepest penetration; bumps, normals
        and pairs are derived from the rows only when asked for."""
        self._arb.get()
        self._cache = None
        if self._arb.empty():
            self._rows = None
            return
        floats = self._arb.floats()
        floats = floats.reshape(-1, 4)
        ints = self._arb.ints().reshape(-1, 3)
        # The cached arbiters include pairs that separated this step (no contact points).
        touching = ints[:, 2] > 0
        if not touching.all():
            ints, floats = ints[touching], floats[touching]
            if len(ints) == 0:
                self._rows = None
                return
        self._rows = (ints, floats)
        # A second contact slot that is unused holds 0, which never raises the maximum. Every
        # arbiter has at least one robot (static shapes never collide with each other), and
        # each robot's skin adds exactly skin to the depth: only when the deepest raw depth
        # could beat the record is the exact per-pair figure worth computing.
        raw = -float(floats[:, 2:4].min())
        if raw - self.skin > self.max_overlap:
            who = self._who(ints)
            # An arbiter cached while a robot was still free outlives its docking: two static
            # bodies never collide, so such a pair holds stale numbers (seen: -44.5), not an
            # overlap. Only pairs with a moving robot count.
            fixed = np.append(docked, True)[who].all(axis=1)
            depth = -np.minimum(floats[:, 2], floats[:, 3])
            robots = (who < self.n).sum(axis=1)
            deepest = float(np.where(fixed, 0.0, depth - self.skin * robots).max())
            if deepest > self.max_overlap:
                self.max_overlap = deepest
                self.max_overlap_time = time

    def _who(self, ints: np.ndarray) -> np.ndarray:
        """(k, 2) robot index of both bodies of each arbiter; n for walls and obstacles."""
        ids = ints[:, :2].ravel()
        pos = np.minimum(np.searchsorted(self._sorted_ids, ids), self.n - 1)
        hit = self._sorted_ids[pos] == ids
        return np.where(hit, self._sorted_robot[pos], self.n).reshape(-1, 2)

    def _summary(self) -> dict[str, np.ndarray]:
        """This step's derived contact facts, each computed once when first asked for."""
        if self._cache is None:
            self._cache = {}
        return self._cache

    def touching(self) -> bool:
        """Whether any two bodies touched in the last step."""
        return self._rows is not None

    def bumped(self) -> np.ndarray:
        """(n,) bool: touched a robot, wall or obstacle during the last step (do not modify)."""
        cache = self._summary()
        if "bumped" not in cache:
            touched = np.zeros(self.n + 1, dtype=bool)
            if self._rows is not None:
                touched[self._who(self._rows[0])] = True
            cache["bumped"] = touched[: self.n]
        return cache["bumped"]

    def normals(self) -> np.ndarray:
        """(n, 2) mean contact normal of each robot, normalised; zeros where it touched nothing
        (do not modify)."""
        cache = self._summary()
        if "normals" not in cache:
            n = self.n
            normals = np.zeros((n, 2))
            if self._rows is not None:
                who = self._who(self._rows[0])
                normal = self._rows[1][:, 0:2]
                # The normal points from body a toward body b: a touched along +normal, b along
                # -normal.
                idx = who.T.ravel()
                nx = np.concatenate([normal[:, 0], -normal[:, 0]])
                ny = np.concatenate([normal[:, 1], -normal[:, 1]])
                sx = np.bincount(idx, weights=nx, minlength=n + 1)[:n]
                sy = np.bincount(idx, weights=ny, minlength=n + 1)[:n]
                norm = np.hypot(sx, sy)
                safe = np.where(norm > 0, norm, 1.0)
                normals = np.stack([sx / safe, sy / safe], axis=1)
            cache["normals"] = normals
        return cache["normals"]

    def pairs(self) -> np.ndarray:
        """(k, 2) pairs (i, j) in contact during the last step, sorted: robot pairs as i < j,
        and (i, -1) for robot i touching a wall, an obstacle or anything else."""
        if self._rows is None:
            return np.zeros((0, 2), dtype=np.intp)
        who = self._who(self._rows[0])
        lo, hi = who.min(axis=1), who.max(axis=1)
        pairs = np.stack([lo, np.where(hi == self.n, -1, hi)], axis=1).astype(np.intp)
        return pairs[np.lexsort((pairs[:, 1], pairs[:, 0]))]
