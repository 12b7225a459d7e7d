"""The physical world of a DAM run: a pymunk space seen from above, with vectorised access.

Robots are unit squares driven by the thesis' differential-drive model (r = l = 1): wheel speeds
v1, v2 give a forward speed v1 + v2 along the heading and a turn rate v1 - v2. Each robot body is
tied to an invisible kinematic *control body* by a PivotJoint and a GearJoint with no position
bias and bounded force (the pattern of pymunk's tank example): the control body carries the
commanded velocity, and the joints act like wheel traction, so robots accelerate, push, block
and get stuck physically while overlapping only by a few hundredths of a unit (setting
``body.velocity`` directly would let robots drive into each other).

Everything per step is done on numpy arrays over all robots: velocities go in and poses,
velocities and contacts come out through ``pymunk.batch``, one call each, instead of a Python
loop over bodies. Bumps come from the same batch read of the contact arbiters rather than
``space.on_collision`` callbacks, which would cost a Python call per contact per step
(``benchmarks/sim_speed.py`` prints the step rate). The arena spans [0, width] x [0, height];
walls are thick boxes outside it. pymunk stays inside ``shapec.sim``: nothing outside this
package imports it.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np
import pymunk
import pymunk.autogeometry
import pymunk.batch as pb

if TYPE_CHECKING:
    from scipy.spatial import cKDTree

#: Average drive speed of the thesis' robots (Table 3.4: about 0.17 m/s = 1.7 sizes/s).
CRUISE_SPEED = 1.7
#: Hard cap on forward speed: the thesis' longest runs need about 3 sizes/s for short spells.
MAX_SPEED = 3.0
#: Hard cap on turn rate [rad/s].
MAX_TURN = math.pi

_ROBOT_TYPE = 1
_WALL_TYPE = 2
_OBSTACLE_TYPE = 3
_WALL_THICKNESS = 2.0

_READ_FIELDS = (
    pb.BodyFields.ANGLE
    | pb.BodyFields.POSITION
    | pb.BodyFields.VELOCITY
    | pb.BodyFields.ANGULAR_VELOCITY
)
_WRITE_FIELDS = pb.BodyFields.VELOCITY | pb.BodyFields.ANGULAR_VELOCITY
_ARBITER_FIELDS = (
    pb.ArbiterFields.BODY_A_ID
    | pb.ArbiterFields.BODY_B_ID
    | pb.ArbiterFields.NORMAL
    | pb.ArbiterFields.CONTACT_COUNT
    | pb.ArbiterFields.DISTANCE_1
    | pb.ArbiterFields.DISTANCE_2
)


def _wrap(angle: np.ndarray | float) -> np.ndarray | float:
    """Angles into [-pi, pi)."""
    return (np.asarray(angle) + math.pi) % (2.0 * math.pi) - math.pi


def _is_convex(points: np.ndarray) -> bool:
    """Whether a simple polygon's vertices turn one way only."""
    d = np.roll(points, -1, axis=0) - points
    cross = d[:, 0] * np.roll(d[:, 1], -1) - d[:, 1] * np.roll(d[:, 0], -1)
    return bool(np.all(cross >= -1e-12) or np.all(cross <= 1e-12))


def _convex_parts(points: np.ndarray) -> list[list[tuple[float, float]]]:
    """A polygon as convex pieces pymunk can collide (Poly takes the convex hull otherwise)."""
    pts = [(float(x), float(y)) for x, y in points]
    if _is_convex(points):
        return [pts]
    closed = [*pts, pts[0]]
    if pymunk.area_for_poly(closed) < 0:
        closed = closed[::-1]  # convex_decomposition wants the other winding
    return [
        list(map(tuple, part)) for part in pymunk.autogeometry.convex_decomposition(closed, 0.0)
    ]


class _Batch:
    """One ``pymunk.batch`` transfer, called straight through its cffi functions.

    ``pymunk.batch.get_space_bodies`` and friends allocate a struct and look up an Enum value
    on every call; in a step of 30 robots that wrapper cost as much as our own numpy work. This
    keeps the struct, reuses the numpy views while the C array stays where it is, and is
    otherwise exactly what the wrapper does (pymunk 7.4, pinned below 8 in pyproject)."""

    def __init__(
        self, space: pymunk.Space, fields: pb.BodyFields | pb.ArbiterFields, func: str
    ) -> None:
        self.buffer = pb.Buffer()
        self._space = space._space
        self._func = pb.ffi.addressof(pb.lib, func)
        self._data = pb.ffi.new("pmBatchedData *")
        self._data.fields = fields.value
        self._data.floatArray = self.buffer._float_arr
        self._data.intArray = self.buffer._int_arr
        self._views: dict[tuple[int, int, str], np.ndarray] = {}
        self._arbiters = func == "pmSpaceArbiterIteratorFuncBatched"

    def get(self) -> None:
        """Fill the buffer from the space (bodies or cached arbiters)."""
        self.buffer._float_arr.num = 0
        self.buffer._int_arr.num = 0
        if self._arbiters:
            pb.lib.cpSpaceEachCachedArbiter(self._space, self._func, self._data)
        else:
            pb.lib.cpSpaceEachBody(self._space, self._func, self._data)

    def put(self) -> None:
        """Write the float buffer (an array the caller set once with set_float_buf and keeps
        alive) into the bodies."""
        arr = self.buffer._float_arr
        num = arr.num
        arr.num = 0
        pb.lib.cpSpaceEachBody(self._space, self._func, self._data)
        arr.num = num

    def floats(self) -> np.ndarray:
        return self._view(self.buffer._float_arr, np.float64, "d")

    def ints(self) -> np.ndarray:
        return self._view(self.buffer._int_arr, np.uintp, "i")

    def _view(self, arr: object, dtype: type, kind: str) -> np.ndarray:
        num = arr.num  # type: ignore[attr-defined]
        key = (int(pb.ffi.cast("uintptr_t", arr.arr)), num, kind)  # type: ignore[attr-defined]
        view = self._views.get(key)
        if view is None:
            size = pb.ffi.sizeof("cpFloat" if kind == "d" else "uintptr_t")
            raw = pb.ffi.buffer(arr.arr, size * num)  # type: ignore[attr-defined]
            view = np.frombuffer(raw, dtype=dtype) if num else np.zeros(0, dtype=dtype)
            if len(self._views) > 64:  # the arrays grew and moved: forget old places
                self._views.clear()
            self._views[key] = view
        return view


class World:
    """A pymunk space seen from above: walls, static obstacles, square robots, the organism.

    Robots are indexed 0..N-1 in the order they were added. Docked robots are static bodies at
    their exact lattice pose: other robots collide with them but cannot move them.
    """

    def __init__(
        self,
        width: float,
        height: float,
        *,
        dt: float = 0.05,
        obstacles: Sequence[np.ndarray] = (),
        max_speed: float = MAX_SPEED,
        max_turn: float = MAX_TURN,
        cruise_speed: float = CRUISE_SPEED,
        traction: float = 60.0,
        friction: float = 0.3,
        iterations: int = 4,
        substeps: int = 2,
        skin: float = 0.02,
    ) -> None:
        """``traction`` is the largest force [mass units * sizes/s^2] the wheels exert (the
        joints' max_force): at 60 a robot reaches 3 sizes/s within one 0.05 s step, and two
        robots driven head on into each other stall rather than push through."""
        if width <= 0 or height <= 0:
            raise ValueError(f"arena must have a positive size, got {width} x {height}")
        if dt <= 0:
            raise ValueError(f"dt must be positive, got {dt}")
        self.width = float(width)
        self.height = float(height)
        self.dt = float(dt)
        self.max_speed = float(max_speed)
        self.max_turn = float(max_turn)
        self.cruise_speed = float(cruise_speed)
        self.traction = float(traction)
        self.friction = float(friction)
        self.substeps = int(substeps)
        self.skin = float(skin)
        self.time = 0.0
        self.steps = 0
        self.obstacles: list[np.ndarray] = [np.asarray(p, dtype=float) for p in obstacles]

        space = pymunk.Space()
        space.gravity = (0.0, 0.0)
        space.iterations = int(iterations)
        # Chipmunk's default slop (0.1) lets shapes rest 0.1 units inside each other.
        space.collision_slop = 0.005
        space.collision_bias = pow(1.0 - 0.3, 60.0)
        self._space = space
        self._add_walls()
        self._add_obstacles()

        self._bodies: list[pymunk.Body] = []
        self._controls: list[pymunk.Body] = []
        self._joints: list[tuple[pymunk.Constraint, pymunk.Constraint]] = []
        # Per robot (angle, x, y, vx, vy, w) as read after the last step; angle unwrapped.
        self._state = np.zeros((0, 6))
        self._pose_cache: np.ndarray | None = None
        self._any_docked = False
        self._free = np.zeros(0)
        self._v = np.zeros(0)
        self._w = np.zeros(0)
        self._docked = np.zeros(0, dtype=bool)
        self._dist = np.zeros(0)
        self._contacts: tuple[np.ndarray, np.ndarray] | None = None
        self._contact_cache: dict[str, np.ndarray] | None = None
        self._max_overlap = 0.0
        self._max_overlap_time = 0.0
        self._tree = None  # cKDTree over the current poses, built lazily

        self._read = _Batch(space, _READ_FIELDS, "pmSpaceBodyGetIteratorFuncBatched")
        self._arb = _Batch(space, _ARBITER_FIELDS, "pmSpaceArbiterIteratorFuncBatched")
        self._dirty = True  # body set or types changed: rebuild the row layout

    # ------------------------------------------------------------------ construction
    def _add_walls(self) -> None:
        w, h, t = self.width, self.height, _WALL_THICKNESS
        body = self._space.static_body
        boxes = (
            ((-t, -t), (0.0, h + t)),
            ((w, -t), (w + t, h + t)),
            ((-t, -t), (w + t, 0.0)),
            ((-t, h), (w + t, h + t)),
        )
        for (x0, y0), (x1, y1) in boxes:
            shape = pymunk.Poly(body, [(x0, y0), (x1, y0), (x1, y1), (x0, y1)])
            shape.friction = self.friction
            shape.collision_type = _WALL_TYPE
            self._space.add(shape)

    def _add_obstacles(self) -> None:
        body = self._space.static_body
        for poly in self.obstacles:
            if poly.ndim != 2 or poly.shape[1] != 2 or len(poly) < 3:
                raise ValueError(f"an obstacle must be a (k >= 3, 2) polygon, got {poly.shape}")
            for part in _convex_parts(poly):
                shape = pymunk.Poly(body, part)
                shape.friction = self.friction
                shape.collision_type = _OBSTACLE_TYPE
                self._space.add(shape)

    def add_robot(self, x: float, y: float, phi: float) -> int:
        """Put a free robot (centre x, y, heading phi) into the world; returns its index."""
        if not (0.0 <= x <= self.width and 0.0 <= y <= self.height):
            raise ValueError(f"robot centre ({x}, {y}) lies outside the arena")
        body = pymunk.Body()
        body.position = (float(x), float(y))
        body.angle = float(phi)
        # The square with a thin rounded skin: contacts start a little before the squares
        # touch, which keeps the squares' own overlap small at speed (see max_overlap).
        shape = pymunk.Poly.create_box(body, (1.0, 1.0), radius=self.skin)
        shape.mass = 1.0
        shape.friction = self.friction
        shape.collision_type = _ROBOT_TYPE
        control = pymunk.Body(body_type=pymunk.Body.KINEMATIC)
        control.position = body.position
        self._space.add(body, shape, control)
        joints = self._make_joints(control, body)
        self._space.add(*joints)
        self._bodies.append(body)
        self._controls.append(control)
        self._joints.append(joints)

        self._state = np.vstack([self._state, [float(phi), x, y, 0.0, 0.0, 0.0]])
        self._pose_cache = None
        self._v = np.append(self._v, 0.0)
        self._w = np.append(self._w, 0.0)
        self._docked = np.append(self._docked, False)
        self._free = np.append(self._free, 1.0)
        self._dist = np.append(self._dist, 0.0)
        self._contacts = None
        self._contact_cache = None
        self._dirty = True
        self._tree = None
        return len(self._bodies) - 1

    def _make_joints(
        self, control: pymunk.Body, body: pymunk.Body
    ) -> tuple[pymunk.Constraint, pymunk.Constraint]:
        """Wheel traction: velocity-only joints (max_bias 0) with bounded force."""
        pivot = pymunk.PivotJoint(control, body, (0.0, 0.0), (0.0, 0.0))
        pivot.max_bias = 0.0
        pivot.max_force = self.traction
        gear = pymunk.GearJoint(control, body, 0.0, 1.0)
        gear.max_bias = 0.0
        # Torque for the same angular response: I = 1/6 for a unit square of mass 1.
        gear.max_force = self.traction / 6.0 * 2.0
        return pivot, gear

    # ------------------------------------------------------------------ reading
    @property
    def n(self) -> int:
        """Number of robots."""
        return len(self._bodies)

    @property
    def _pose(self) -> np.ndarray:
        """(N, 3) x, y, wrapped phi, computed once per step (callers must not modify it)."""
        if self._pose_cache is None:
            st = self._state
            pose = np.empty((len(st), 3))
            pose[:, 0:2] = st[:, 1:3]
            pose[:, 2] = _wrap(st[:, 0])
            self._pose_cache = pose
        return self._pose_cache

    def poses(self) -> np.ndarray:
        """(N, 3) x, y, phi with phi in [-pi, pi) (a fresh array)."""
        return self._pose.copy()

    def positions(self) -> np.ndarray:
        """(N, 2) robot centres (a fresh array)."""
        return self._state[:, 1:3].copy()

    def velocities(self) -> np.ndarray:
        """(N, 3) measured vx, vy, angular velocity after the last step (a fresh array)."""
        return self._state[:, 3:6].copy()

    def commands(self) -> tuple[np.ndarray, np.ndarray]:
        """The clipped (forward speed, turn rate) in force, each (N,)."""
        return self._v.copy(), self._w.copy()

    def bumped(self) -> np.ndarray:
        """(N,) bool: touched a robot, wall or obstacle during the last step."""
        return self._bumped_now().copy()

    def bump_normals(self) -> np.ndarray:
        """(N, 2) world-frame unit vector from the robot toward what it touched in the last step
        (mean over its contacts, normalised), zeros where it touched nothing."""
        return self._normals_now().copy()

    def docked(self) -> np.ndarray:
        """(N,) bool: part of the organism (static)."""
        return self._docked.copy()

    def distance_travelled(self) -> np.ndarray:
        """(N,) cumulative path length of each robot's centre."""
        return self._dist.copy()

    def max_overlap(self) -> float:
        """Largest penetration depth between any two bodies seen so far (for the validator)."""
        return self._max_overlap

    def max_overlap_time(self) -> float:
        """Simulated time at which ``max_overlap`` was seen."""
        return self._max_overlap_time

    def inside_arena(self, tol: float = 0.1) -> np.ndarray:
        """(N,) bool: every corner of the robot's square lies inside the arena, within tol
        (the same small tolerance as overlaps: a robot pressed into a wall by its neighbours
        sinks in by a few hundredths)."""
        corners = self.corners()
        x, y = corners[..., 0], corners[..., 1]
        ok = (x >= -tol) & (x <= self.width + tol) & (y >= -tol) & (y <= self.height + tol)
        return ok.all(axis=1)

    def corners(self) -> np.ndarray:
        """(N, 4, 2) the corners of every robot's square."""
        x, y, phi = self._pose[:, 0:1], self._pose[:, 1:2], self._pose[:, 2:3]
        c, s = np.cos(phi), np.sin(phi)
        lx = np.array([0.5, -0.5, -0.5, 0.5])
        ly = np.array([0.5, 0.5, -0.5, -0.5])
        return np.stack([x + lx * c - ly * s, y + lx * s + ly * c], axis=-1)

    def _kdtree(self) -> cKDTree:
        if self._tree is None:
            from scipy.spatial import cKDTree

            self._tree = cKDTree(self._pose[:, :2])
        return self._tree

    def neighbours(self, radius: float) -> list[np.ndarray]:
        """For each robot, the indices of other robots whose centres lie within radius."""
        if self.n == 0:
            return []
        found = self._kdtree().query_ball_point(self._pose[:, :2], float(radius))
        return [
            np.array([j for j in sorted(lst) if j != i], dtype=np.intp)
            for i, lst in enumerate(found)
        ]

    def neighbour_pairs(self, radius: float) -> np.ndarray:
        """(k, 2) int pairs i < j of robots whose centres are within radius, sorted."""
        if self.n < 2:
            return np.zeros((0, 2), dtype=np.intp)
        pairs = self._kdtree().query_pairs(float(radius), output_type="ndarray")
        if len(pairs) == 0:
            return np.zeros((0, 2), dtype=np.intp)
        order = np.lexsort((pairs[:, 1], pairs[:, 0]))
        return pairs[order].astype(np.intp)

    # ------------------------------------------------------------------ driving
    def set_wheels(self, v1: np.ndarray, v2: np.ndarray) -> None:
        """Wheel speeds of the thesis model (r = l = 1): forward speed v1 + v2, turn rate
        v1 - v2, clipped to max_speed / max_turn. Docked robots ignore them."""
        v1 = np.asarray(v1, dtype=float)
        v2 = np.asarray(v2, dtype=float)
        self.set_velocity(v1 + v2, v1 - v2)

    def set_velocity(self, v: np.ndarray, w: np.ndarray) -> None:
        """Forward speed and turn rate directly (each (N,) or a scalar), clipped likewise."""
        np.clip(v, -self.max_speed, self.max_speed, out=self._v)
        np.clip(w, -self.max_turn, self.max_turn, out=self._w)
        if self._any_docked:
            self._v[self._docked] = 0.0
            self._w[self._docked] = 0.0

    def step(self) -> None:
        """Advance the physics by dt; collisions are physical.

        The hot loop of every run: a handful of numpy operations over all robots, one batch
        write, the pymunk steps, one batch read of bodies and one of contacts."""
        if self._dirty:
            self._relayout()
        phi = self._state[:, 0]
        out = self._out
        out[:] = self._rows[:, 3:6]  # every body keeps its velocity ...
        ctrl = self._ctrl_rows  # ... but the control bodies get the commands
        v = self._v
        out[ctrl, 0] = v * np.cos(phi)
        out[ctrl, 1] = v * np.sin(phi)
        out[ctrl, 2] = self._w
        self._write.put()
        for _ in range(self.substeps):
            self._space.step(self._h)
        self.time += self.dt
        self.steps += 1
        if self._bodies:
            self._read_bodies()
            self._read_contacts()

    def _relayout(self) -> None:
        """Map batch rows to robots after bodies were added or changed type (the native body
        order changes then)."""
        buf = pb.Buffer()
        pb.get_space_bodies(self._space, pb.BodyFields.BODY_ID, buf)
        ids = np.frombuffer(buf.int_buf(), dtype=np.uintp).copy()
        row_of = {int(b): r for r, b in enumerate(ids)}
        self._body_rows = np.array([row_of[b.id] for b in self._bodies], dtype=np.intp)
        self._ctrl_rows = np.array([row_of[c.id] for c in self._controls], dtype=np.intp)
        robot_ids = np.array([b.id for b in self._bodies], dtype=np.uintp)
        order = np.argsort(robot_ids)
        self._sorted_ids = robot_ids[order]
        self._sorted_robot = order.astype(np.intp)
        self._out = np.zeros((len(ids), 3))
        self._write = _Batch(self._space, _WRITE_FIELDS, "pmSpaceBodySetIteratorFuncBatched")
        self._write.buffer.set_float_buf(self._out.reshape(-1))
        self._nrows = len(ids)
        self._h = self.dt / self.substeps
        self._any_docked = bool(self._docked.any())
        self._free = (~self._docked).astype(float)
        self._read_bodies()
        self._dirty = False

    def _read_bodies(self) -> None:
        """Robot rows (angle, x, y, vx, vy, w) from one batch read; path length accumulates."""
        self._read.get()
        rows = self._read.floats().reshape(self._nrows, 6)
        self._rows = rows
        new = rows[self._body_rows]
        d = new[:, 1:3] - self._state[:, 1:3]
        moved = np.sqrt(np.einsum("ij,ij->i", d, d))
        if self._any_docked:
            moved *= self._free
        self._dist += moved
        self._state = new
        self._pose_cache = None
        self._tree = None

    def _read_contacts(self) -> None:
        """Keep this step's contact rows and track the deepest penetration; bumps, normals
        and pairs are derived from the rows only when asked for."""
        self._arb.get()
        self._contact_cache = None
        floats = self._arb.floats()
        if len(floats) == 0:
            self._contacts = None
            return
        floats = floats.reshape(-1, 4)
        ints = self._arb.ints().reshape(-1, 3)
        # The cached arbiters include pairs that separated this step (no contact points).
        touching = ints[:, 2] > 0
        if not touching.all():
            ints, floats = ints[touching], floats[touching]
            if len(ints) == 0:
                self._contacts = None
                return
        self._contacts = (ints, floats)
        # A second contact slot that is unused holds 0, which never raises the maximum. Every
        # arbiter has at least one robot (static shapes never collide with each other), and
        # each robot's skin adds exactly skin to the depth: only when the deepest raw depth
        # could beat the record is the exact per-pair figure worth computing.
        raw = -float(floats[:, 2:4].min())
        if raw - self.skin > self._max_overlap:
            who = self._who(ints)
            # An arbiter cached while a robot was still free outlives its docking: two static
            # bodies never collide, so such a pair holds stale numbers (seen: -44.5), not an
            # overlap. Only pairs with a moving robot count.
            fixed = np.append(self._docked, True)[who].all(axis=1)
            depth = -np.minimum(floats[:, 2], floats[:, 3])
            robots = (who < self.n).sum(axis=1)
            deepest = float(np.where(fixed, 0.0, depth - self.skin * robots).max())
            if deepest > self._max_overlap:
                self._max_overlap = deepest
                self._max_overlap_time = self.time

    def _who(self, ints: np.ndarray) -> np.ndarray:
        """(k, 2) robot index of both bodies of each arbiter; n for walls and obstacles."""
        ids = ints[:, :2].ravel()
        pos = np.minimum(np.searchsorted(self._sorted_ids, ids), self.n - 1)
        hit = self._sorted_ids[pos] == ids
        return np.where(hit, self._sorted_robot[pos], self.n).reshape(-1, 2)

    def _contact_summary(self) -> dict[str, np.ndarray]:
        """This step's derived contact facts, each computed once when first asked for."""
        if self._contact_cache is None:
            self._contact_cache = {}
        return self._contact_cache

    def _bumped_now(self) -> np.ndarray:
        cache = self._contact_summary()
        if "bumped" not in cache:
            touched = np.zeros(self.n + 1, dtype=bool)
            if self._contacts is not None:
                touched[self._who(self._contacts[0])] = True
            cache["bumped"] = touched[: self.n]
        return cache["bumped"]

    def _normals_now(self) -> np.ndarray:
        cache = self._contact_summary()
        if "normals" not in cache:
            n = self.n
            normals = np.zeros((n, 2))
            if self._contacts is not None:
                who = self._who(self._contacts[0])
                normal = self._contacts[1][:, 0:2]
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

    def contacts(self) -> np.ndarray:
        """(k, 2) pairs (i, j) of bodies in contact during the last step, sorted: robot pairs
        as i < j, and (i, -1) for robot i touching a wall, an obstacle or anything else."""
        if self._contacts is None:
            return np.zeros((0, 2), dtype=np.intp)
        who = self._who(self._contacts[0])
        lo, hi = who.min(axis=1), who.max(axis=1)
        pairs = np.stack([lo, np.where(hi == self.n, -1, hi)], axis=1).astype(np.intp)
        return pairs[np.lexsort((pairs[:, 1], pairs[:, 0]))]

    # ------------------------------------------------------------------ organism
    def dock(self, i: int, x: float, y: float, phi: float) -> None:
        """Fix robot i at this exact pose as part of the organism (static, exact lattice pose)."""
        body = self._bodies[i]
        if not self._docked[i]:
            self._space.remove(*self._joints[i])
            body.velocity = (0.0, 0.0)
            body.angular_velocity = 0.0
            body.body_type = pymunk.Body.STATIC
        body.position = (float(x), float(y))
        body.angle = float(phi)
        self._space.reindex_shapes_for_body(body)
        self._controls[i].velocity = (0.0, 0.0)
        self._controls[i].angular_velocity = 0.0
        self._docked[i] = True
        self._any_docked = True
        self._free[i] = 0.0
        self._state[i] = (float(phi), x, y, 0.0, 0.0, 0.0)
        self._pose_cache = None
        self._v[i] = 0.0
        self._w[i] = 0.0
        self._dirty = True
        self._tree = None

    def undock(self, i: int) -> None:
        """Free robot i again (dynamic, at rest, wheels stopped)."""
        if not self._docked[i]:
            return
        body = self._bodies[i]
        body.body_type = pymunk.Body.DYNAMIC
        body.mass = 1.0
        body.moment = pymunk.moment_for_box(1.0, (1.0, 1.0))
        body.velocity = (0.0, 0.0)
        body.angular_velocity = 0.0
        self._space.add(*self._joints[i])
        self._docked[i] = False
        self._free[i] = 1.0
        self._any_docked = bool(self._docked.any())
        self._dirty = True
