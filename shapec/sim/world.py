"""The physical world of a DAM run: a pymunk space seen from above, with vectorised access.

Robots are unit squares driven by the thesis' differential-drive model (r = l = 1): wheel speeds
v1, v2 give a forward speed v1 + v2 along the heading and a turn rate v1 - v2. The wheels act
as traction of bounded force: every step each robot's velocity moves toward the commanded one
by at most the impulse the wheels can give in a step (``traction`` * dt for the linear part,
the matching torque for the turn), and pymunk's contact solver then resolves the collisions, so
robots accelerate, push, block and get stuck physically while overlapping only by a few
hundredths of a unit (setting ``body.velocity`` to the command outright would be a drive of
infinite force: robots would drive into each other). The drive is a few numpy expressions
over all robots, written as forces; the space holds only the robots' bodies, so its step costs
the bodies and their contacts and not two wheel joints a robot (see ``_drive``).

Everything per step is done on numpy arrays over all robots: velocities go in and poses and
velocities come out through ``pymunk.batch`` (``shapec.sim.batch``), one call each, instead of
a Python loop over bodies; bumps, contact normals and the overlap record come from the contact
bookkeeping (``shapec.sim.contacts``). Above ``KERNEL_MIN`` robots the numpy work of a step
runs as compiled kernels (``shapec.sim.step_kernels``, the same float operations), and the work
that touches nothing in the space (the lone robots' integration, the next step's lone check)
runs in a worker thread (``shapec.sim.overlap``) while chipmunk steps or the caller senses:
the same run, bit for bit. ``benchmarks/sim_speed.py`` prints the step rate. The arena spans
[0, width] x [0, height]; walls are thick boxes outside it (``shapec.sim.static``). pymunk
stays inside ``shapec.sim``: nothing outside this package imports it.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np
import pymunk
import pymunk.batch as pb
from pymunk._chipmunk import lib as _cp

from shapec.lattice import wrap_array
from shapec.sim.batch import Batch
from shapec.sim.compiled import loaded as kernels_loaded
from shapec.sim.contacts import Contacts
from shapec.sim.lone import Lone, coast
from shapec.sim.overlap import Job, worker
from shapec.sim.static import add_obstacles, add_walls

#: Average drive speed of the thesis' robots (Table 3.4: about 0.17 m/s = 1.7 sizes/s).
CRUISE_SPEED = 1.7
#: Hard cap on forward speed: the thesis' longest runs need about 3 sizes/s for short spells.
MAX_SPEED = 3.0
#: Hard cap on turn rate [rad/s].
MAX_TURN = math.pi

#: Above this many robots the world takes lone robots out of the space by default: on DAM
#: runs (CPU clock, one process) a 300-robot run costs 1.15x with it, a 1,000-robot run
#: about the same, a 10,000-robot run 0.6x.
LONE_MIN = 1000

#: Above this many robots the world's step runs as compiled kernels (``shapec.sim.step_kernels``):
#: the same float operations, bit for bit, without dozens of numpy calls over all robots. The
#: sensors import numba above the same size (``sensing.PAIRWISE_MAX``), so a smaller run never
#: pays its import (about 1.5 s here).
KERNEL_MIN = 200

#: Whether a compiled world hands work to a second thread by default (``shapec.sim.overlap``;
#: benchmarks switch it off to compare).
OVERLAP = True

#: Weight of the last step in the turn the wheels hold against contacts (see World._drive).
HOLD_GAIN = 0.5
#: The most turn rate [rad/s] held against contacts.
HOLD_MAX = 1.0

_ROBOT_TYPE = 1

_READ_FIELDS = (
    pb.BodyFields.ANGLE
    | pb.BodyFields.POSITION
    | pb.BodyFields.VELOCITY
    | pb.BodyFields.ANGULAR_VELOCITY
)
_WRITE_FIELDS = pb.BodyFields.FORCE | pb.BodyFields.TORQUE
_max = np.maximum.reduce  # ndarray.max without its Python wrapper


def _nothing_pending(space: pymunk.Space) -> bool:
    """Whether ``space.step`` would do nothing but the native step: no bodies to check, no
    adds, removes or post-step callbacks queued (the world registers no collision callbacks,
    so nothing can queue them during a step). Then the native step is called directly: the
    wrapper's bookkeeping cost as much as the step itself in a small swarm."""
    return not (
        space._bodies_to_check
        or space._add_later
        or space._remove_later
        or space._post_step_callbacks
        or space._removed_shapes
    )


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
        body: float | None = None,
        lone: bool | None = None,
        compiled: bool | None = None,
        overlap: bool | None = None,
    ) -> None:
        """``traction`` is the largest force [mass units * sizes/s^2] the wheels exert: at 60
        a robot reaches 3 sizes/s within one 0.05 s step, and two robots driven head on into
        each other stall rather than push through. ``iterations`` and ``substeps`` are the
        contact solver's: each step is ``substeps`` space steps of dt / substeps. With ``lone``
        a robot that can touch nothing before the next step is outside the space (see
        ``shapec.sim.lone``): the same motion, a cheaper step in a big sparse swarm, a dearer
        one in a small swarm (numpy calls on a few rows); by default it is on above
        ``LONE_MIN`` robots. With ``compiled`` the step's numpy work runs as compiled kernels
        (by default above ``KERNEL_MIN`` robots, or in a process that has loaded them,
        ``shapec.sim.compiled``), and with ``overlap`` as well the lone robots'
        integration runs in a worker thread during chipmunk's native step and the next step's
        lone check while the caller senses (by default ``OVERLAP``): the same run, bit for bit,
        either way."""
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
        self.body = 1.0 + 2.0 * self.skin if body is None else float(body)
        if not 2.0 * self.skin < self.body <= 1.0 + 2.0 * self.skin:
            raise ValueError(f"body must be in (2 skin, 1 + 2 skin], got {body}")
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
        self._cp_space = space._space  # the native space, for the direct step
        add_walls(space, self.width, self.height, self.friction)
        add_obstacles(space, self.obstacles, self.friction)

        self._bodies: list[pymunk.Body] = []
        self._body_ids: list[int] = []  # native ids of the bodies (fixed)
        # The most the wheels change a robot's velocity in one step: the linear impulse
        # traction * dt on a body of mass 1, and a torque of traction / 3 on its moment.
        self._dv_max = self.traction * self.dt
        core = self.body - 2.0 * self.skin
        self._moment = pymunk.moment_for_box(1.0, (core, core))
        self._dw_max = self.traction / 3.0 * self.dt / self._moment
        # Per robot (angle, x, y, vx, vy, w) as read after the last step; angle unwrapped.
        self._state = np.zeros((0, 6))
        self._pose_cache: np.ndarray | None = None
        self._any_docked = False
        self._free = np.zeros(0)
        self._v = np.zeros(0)
        self._w = np.zeros(0)
        self._docked = np.zeros(0, dtype=bool)
        self._dist = np.zeros(0)
        self._aimed = np.zeros(0)  # per robot, the turn rate the drive aimed for last step
        self._hold = np.zeros(0)  # per robot, the turn held against contacts' spin
        self._holding = False  # some robot holds a turn

        self._read = Batch(space, _READ_FIELDS, "pmSpaceBodyGetIteratorFuncBatched")
        self._ids = Batch(space, pb.BodyFields.BODY_ID, "pmSpaceBodyGetIteratorFuncBatched")
        self._contacts = Contacts(space, self.skin)
        self._cp_bodies: list[object] = []  # the robots' native bodies and shapes
        self._cp_shapes: list[object] = []
        self._inside = np.zeros(0, dtype=bool)  # the robot's body and shape are in the space
        self._force = np.zeros((0, 3))  # per robot, the drive's force and torque this step
        # The circumradius of a robot's square, its rounded skin included.
        radius = (self.body - 2.0 * self.skin) / math.sqrt(2.0) + self.skin
        self._lone = Lone(radius, self.width, self.height, self.obstacles)
        self._lone_wanted = lone
        self._lone_on = False
        self._compiled_wanted = compiled
        self._kernels: dict[str, Any] | None = None  # the compiled step, if on
        self._overlap_on = OVERLAP if overlap is None else bool(overlap)
        self._lone_ahead: Job | None = None  # the next step's lone check, running ahead
        self._since_command = 0  # steps since the last set_velocity
        self._command_period = 0  # steps between the two set_velocity calls before
        self._body_id_arr = np.zeros(0, dtype=np.uintp)
        self._dirty = True  # body set or types changed: rebuild the row layout

    # ------------------------------------------------------------------ construction
    def add_robot(self, x: float, y: float, phi: float) -> int:
        """Put a free robot (centre x, y, heading phi) into the world; returns its index."""
        return self.add_robots([(x, y, phi)])[0]

    def add_robots(self, poses: Sequence[tuple[float, float, float]]) -> list[int]:
        """Put free robots (centre x, y, heading phi each) into the world, in order; returns
        their indices. The per-robot arrays grow once for all of them (adding robots one at a
        time copied them each time: quadratic in a swarm of thousands)."""
        first = len(self._bodies)
        rows = [(float(phi), float(x), float(y), 0.0, 0.0, 0.0) for x, y, phi in poses]
        for _, x, y, *_ in rows:  # all checked before any is added
            if not (0.0 <= x <= self.width and 0.0 <= y <= self.height):
                raise ValueError(f"robot centre ({x}, {y}) lies outside the arena")
        for phi, x, y, *_ in rows:
            self._add_bodies(x, y, phi)
        k = len(rows)
        if k == 0:
            return []
        self._state = np.concatenate([self._state, np.array(rows, dtype=float)])
        self._pose_cache = None
        self._v = np.concatenate([self._v, np.zeros(k)])
        self._w = np.concatenate([self._w, np.zeros(k)])
        self._docked = np.concatenate([self._docked, np.zeros(k, dtype=bool)])
        self._free = np.concatenate([self._free, np.ones(k)])
        self._dist = np.concatenate([self._dist, np.zeros(k)])
        self._aimed = np.concatenate([self._aimed, np.zeros(k)])
        self._hold = np.concatenate([self._hold, np.zeros(k)])
        self._inside = np.concatenate([self._inside, np.ones(k, dtype=bool)])
        self._force = np.concatenate([self._force, np.zeros((k, 3))])
        self._contacts.forget(len(self._bodies))
        self._body_id_arr = np.array(self._body_ids, dtype=np.uintp)
        if self._compiled_wanted is not False and self.n > KERNEL_MIN:
            from shapec.sim.step_kernels import warm  # numba: only big swarms import it

            warm()  # in the swarm's setup, not in its first step
        self._dirty = True
        return list(range(first, first + k))

    def _add_bodies(self, x: float, y: float, phi: float) -> None:
        """One robot's body and shape (a rounded square of mass 1), into the space."""
        body = pymunk.Body()
        body.position = (x, y)
        body.angle = phi
        # The square with a thin rounded skin: contacts start a little before the squares
        # touch, which keeps the squares' own overlap small at speed (see max_overlap).
        core = self.body - 2.0 * self.skin
        shape = pymunk.Poly.create_box(body, (core, core), radius=self.skin)
        shape.friction = self.friction
        shape.collision_type = _ROBOT_TYPE
        body.mass = 1.0  # mass and moment on the body: the moment is the drive's (dock/undock)
        body.moment = self._moment
        self._space.add(body, shape)
        self._bodies.append(body)
        self._cp_bodies.append(body._body)
        self._cp_shapes.append(shape._shape)
        self._body_ids.append(body.id)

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
            pose[:, 2] = wrap_array(st[:, 0])
            self._pose_cache = pose
        return self._pose_cache

    def poses(self) -> np.ndarray:
        """(N, 3) x, y, phi with phi in [-pi, pi) (a fresh array)."""
        return self._pose.copy()

    def pose_view(self) -> np.ndarray:
        """``poses()`` without the copy, for a caller that only reads it before the next step
        (do not modify)."""
        return self._pose

    def docked_count(self) -> int:
        """How many robots are docked."""
        return int(np.count_nonzero(self._docked))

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
        return self._contacts.bumped().copy()

    def bump_normals(self) -> np.ndarray:
        """(N, 2) world-frame unit vector from the robot toward what it touched in the last step
        (mean over its contacts, normalised), zeros where it touched nothing."""
        return self._contacts.normals().copy()

    def docked(self) -> np.ndarray:
        """(N,) bool: part of the organism (static)."""
        return self._docked.copy()

    def distance_travelled(self) -> np.ndarray:
        """(N,) cumulative path length of each robot's centre."""
        return self._dist.copy()

    def max_overlap(self) -> float:
        """Largest penetration depth between any two bodies seen so far (for the validator)."""
        return self._contacts.max_overlap

    def max_overlap_time(self) -> float:
        """Simulated time at which ``max_overlap`` was seen."""
        return self._contacts.max_overlap_time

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

    # ------------------------------------------------------------------ driving
    def set_wheels(self, v1: np.ndarray, v2: np.ndarray) -> None:
        """Wheel speeds of the thesis model (r = l = 1): forward speed v1 + v2, turn rate
        v1 - v2, clipped to max_speed / max_turn. Docked robots ignore them."""
        v1 = np.asarray(v1, dtype=float)
        v2 = np.asarray(v2, dtype=float)
        self.set_velocity(v1 + v2, v1 - v2)

    def set_velocity(self, v: np.ndarray, w: np.ndarray) -> None:
        """Forward speed and turn rate directly (each (N,) or a scalar), clipped likewise."""
        # np.minimum(np.maximum(..)) is np.clip's arithmetic without its three wrapper calls.
        np.minimum(np.maximum(v, -self.max_speed, out=self._v), self.max_speed, out=self._v)
        np.minimum(np.maximum(w, -self.max_turn, out=self._w), self.max_turn, out=self._w)
        if self._any_docked:
            self._v[self._docked] = 0.0
            self._w[self._docked] = 0.0
        self._command_period, self._since_command = self._since_command, 0

    def step(self) -> None:
        """Advance the physics by dt; collisions are physical.

        The hot loop of every run: a handful of numpy operations over all robots (or one
        compiled kernel each in a big swarm), one batch write, the pymunk steps, one batch read
        of bodies and one of contacts."""
        moves = None
        if self._lone_ahead is not None:  # the lone check started after the last step
            moves = self._lone_ahead.join()
            self._lone_ahead = None
            if self._dirty:  # a dock or undock since: check again
                moves = None
        if self._dirty:
            self._relayout()
        if self._lone_on:
            self._update_lone(moves)
        if self._kernels is None:
            self._drive()
        else:
            self._drive_compiled()
        coasting = self._start_coast()
        space, h = self._space, self._h
        for _ in range(self.substeps):
            self._write.put()  # chipmunk clears a body's force after each substep
            if _nothing_pending(space):
                _cp.cpSpaceStep(self._cp_space, h)
            else:
                space.step(h)
        if coasting is not None:
            coasting.join()
        self.time += self.dt
        self.steps += 1
        if self._bodies:
            self._read_bodies(moved=True, coasted=self._kernels is not None)
            self._contacts.read(self._docked, self.time)
        self._since_command += 1
        if self._lone_on and self._kernels is not None and self._overlap_on and self.n:
            self._check_ahead()

    def _check_ahead(self) -> None:
        """Start the next step's lone check in the worker thread if the caller is likely to
        sense and decide before it: if as many steps went by since the last command as
        between the two commands before (a controller's period; right after the first step
        of two, the next step would only wait for the check). The check reads only what this
        step left and what a dock or undock changes (then it is done again): the result is
        the same either way, only where the time goes differs."""
        if self._since_command == self._command_period:
            self._lone_ahead = worker().start(self._lone_check, self._contacts.bumped())

    def _start_coast(self) -> Job | None:
        """With the compiled step, the lone robots' own step (``_coast``) into the next
        state's rows: in the worker thread, while chipmunk steps, if ``overlap`` is on (the
        worker to join before the rows are read), else here."""
        if self._kernels is None or not self.n:
            return None
        args = self._coast_args(self._states[1 - self._which])
        if self._overlap_on and len(self._out_robots):
            return worker().start(self._kernels["coast"], *args)
        self._kernels["coast"](*args)
        return None

    def _drive(self) -> None:
        """The wheels' force and torque on every free robot, the same in each substep: into
        the batch rows of the robots in the space, and kept for those outside.

        Each free robot's velocity is to move toward the commanded one (speed v along its
        heading, turn rate w) by at most ``_dv_max`` (a vector clamp: the wheels push with
        bounded force in any direction) and ``_dw_max``: a lone robot reaches its command
        within a step, a blocked one keeps pushing with bounded force. The change goes in as a
        force because chipmunk applies forces after moving the bodies and before solving the
        contacts: the solver sees the push, where a velocity written before the step would
        move the body into what blocks it first. A robot still in contact also turns against
        the spin the contacts gave it (a running mean, at most ``HOLD_MAX``; more, and a
        wedged robot's held turn winds up into its neighbours): a push off the centre line
        would otherwise turn two robots driven head on round each other, step by step, where
        wheels hold the heading. Two wheel joints a robot to a
        kinematic control body did this inside the solver, at 2.7 times the cost of a space
        step of 10,000 robots without them (docs/dam.md, "How a run is computed")."""
        phi, vxy, vw = self._state_views
        # The turn the contacts gave a robot in the last step: it ended as read, not as the
        # drive aimed it. Held as a running mean (weight HOLD_GAIN): a steady push is met, a
        # flickering one is not amplified.
        hold = self._hold
        if self._contacts.touching() or self._holding:  # else it stays all zeros
            hold *= 1.0 - HOLD_GAIN
            hold -= HOLD_GAIN * (vw - self._aimed)
            hold[~self._contacts.bumped()] = 0.0
            np.minimum(np.maximum(hold, -HOLD_MAX, out=hold), HOLD_MAX, out=hold)
            self._holding = bool(hold.any())
        # d: the change toward the command, (dvx, dvy, dw) a row, into buffers kept from the
        # relayout (at 30 robots the step's cost is the number of numpy calls, not their size).
        d, dxy, dw, sq = self._d, self._dxy, self._dw, self._sq
        np.cos(phi, out=self._d0)
        np.sin(phi, out=self._d1)
        dxy *= self._v_col
        np.subtract(self._w, vw, out=dw)
        dxy -= vxy
        if self._holding:  # else every hold is a zero: adding it could only turn a -0.0 dw
            dw += hold  # into +0.0, and dw is -0.0 only with w +0.0 (w - w is +0.0), where
            # w + torque * h and w + dw come out +0.0 either way: not one bit of state moves.
        lim2 = self._dv_max * self._dv_max
        np.square(dxy, out=self._sq2)
        np.add(self._sq2[:, 0], self._sq2[:, 1], out=sq)
        # Some robot's change is clamped (or a NaN: the full test); 0.0 for a world without robots.
        if not _max(sq, initial=0.0) <= lim2:
            big = sq > lim2
            if big.any():
                d[big, :2] *= (self._dv_max / np.sqrt(sq[big]))[:, None]
        np.minimum(np.maximum(dw, -self._dw_max, out=dw), self._dw_max, out=dw)
        np.add(vw, dw, out=self._aimed)  # docked robots' figures are never used
        # A force f acts for the step's substeps, dt in all, on mass 1: dv = f dt. Spread
        # over the substeps, the push each contact solve meets is that of one substep (half
        # the deepest overlap in a crowd of robots driven into each other, against all of
        # it in the first substep). The scale is 0 on docked robots' rows: a static body's
        # force is never read, and with every robot in the space one scatter writes them all.
        force = self._force
        np.multiply(d, self._scale, out=force)
        if self._all_inside:
            self._out[self._in_rows] = force
        else:
            self._out[self._drive_rows] = force[self._drive_in]

    def _drive_compiled(self) -> None:
        """``_drive`` as one compiled kernel (``step_kernels``), the same float operations."""
        contacts = self._contacts
        update = contacts.touching() or self._holding
        bumped = contacts.bumped() if update else self._docked
        self._holding = self._kernels["drive"](  # type: ignore[index]
            self._state, self._v, self._w, self._aimed, self._hold, bumped, update, HOLD_GAIN,
            HOLD_MAX, self._dv_max, self._dw_max, self._scale, self._force, self._out,
            self._drive_in, self._drive_rows,
        )  # fmt: skip

    def _update_lone(self, moves: int | None = None) -> None:
        """Out of the space for the robots that can touch nothing in this step (body and
        shape), back in for those that could; ``moves``: the compiled check's count, if it
        ran ahead (its masks in ``_back`` and ``_far``)."""
        st = self._state
        if self._kernels is not None:
            if moves is None:
                moves = self._lone_check(self._contacts.bumped())
            if not moves:
                return
            back, far = self._back, self._far
        else:
            vx, vy = st[:, 3], st[:, 4]
            # No body moves faster in this step than the fastest now or the speed limit (the
            # drive aims at most at the limit; equal masses in contact share their speeds).
            fastest = float(np.sqrt((vx * vx + vy * vy).max())) if len(st) else 0.0
            near, far = self._lone.split(st[:, 1:3], max(fastest, self.max_speed) * self.dt)
            far &= self._inside & ~self._docked & ~self._contacts.bumped()
            back = near & ~self._inside
            if not (back.any() or far.any()):
                return
        inside = self._inside
        for i in np.flatnonzero(back).tolist():
            self._enter(i)
        for i in np.flatnonzero(far).tolist():
            self._leave(i)
        inside |= back
        inside &= ~far
        self._map_rows()

    def _lone_check(self, bumped: np.ndarray) -> int:
        """``_update_lone``'s masks into ``_back`` and ``_far`` from the compiled kernels;
        returns how many robots move in or out (reads only numpy arrays: it may run in the
        worker thread)."""
        k = self._kernels
        assert k is not None
        fastest = math.sqrt(k["fastest2"](self._state))
        robot_in, robot_out, static_in, static_out = self._lone.reaches(
            max(fastest, self.max_speed) * self.dt
        )
        return int(k["lone_split"](
            self._state, self._inside, self._docked, bumped, robot_in, robot_out, static_in,
            static_out, self.width, self.height, self._lone.boxes, self._back, self._far,
        ))  # fmt: skip

    # Straight through chipmunk: pymunk's add and remove cost ten times the native calls in
    # Python bookkeeping, and a robot's body and shape only ever go in or out here, never
    # through the Space's own methods. The world keeps both alive.
    def _enter(self, i: int) -> None:
        """Robot i's body, at its state as integrated outside, and its shape into the space."""
        a, x, y, vx, vy, w = self._state[i].tolist()
        body = self._cp_bodies[i]
        _cp.cpBodySetAngle(body, a)
        _cp.cpBodySetPosition(body, (x, y))
        _cp.cpBodySetVelocity(body, (vx, vy))
        _cp.cpBodySetAngularVelocity(body, w)
        _cp.cpSpaceAddBody(self._cp_space, body)
        _cp.cpSpaceAddShape(self._cp_space, self._cp_shapes[i])

    def _leave(self, i: int) -> None:
        _cp.cpSpaceRemoveShape(self._cp_space, self._cp_shapes[i])
        _cp.cpSpaceRemoveBody(self._cp_space, self._cp_bodies[i])

    def _coast(self, idx: np.ndarray) -> np.ndarray:
        """The (angle, x, y, vx, vy, w) rows after this step of the robots ``idx`` outside
        the space (``lone.coast``)."""
        return coast(self._state[idx], self._force[idx], self._h, self._moment, self.substeps)

    def _relayout(self) -> None:
        """After bodies were added or changed type: the batch transfers and the rows."""
        self._write = Batch(self._space, _WRITE_FIELDS, "pmSpaceBodySetIteratorFuncBatched")
        self._contacts.relayout(self._body_id_arr)
        self._h = self.dt / self.substeps
        self._any_docked = bool(self._docked.any())
        self._free = (~self._docked).astype(float)
        self._drive_buffers()
        wanted = self._lone_wanted
        self._lone_on = self.n > LONE_MIN if wanted is None else wanted
        compiled = self._compiled_wanted
        if self.n > KERNEL_MIN or kernels_loaded() if compiled is None else compiled:
            from shapec.sim.step_kernels import KERNELS  # numba: only big swarms import it

            self._kernels = KERNELS
        else:
            self._kernels = None
        if not self._lone_on:
            for i in np.flatnonzero(~self._inside).tolist():
                self._enter(i)
            self._inside[:] = True
        self._map_rows()
        self._read_bodies(moved=False)
        self._dirty = False

    def _drive_buffers(self) -> None:
        """The drive's arrays and views, kept from one relayout to the next (the robot set,
        ``_v`` and ``_free`` change only with one)."""
        n = self.n
        self._d = np.zeros((n, 3))
        self._dxy, self._dw = self._d[:, 0:2], self._d[:, 2]
        self._d0, self._d1 = self._d[:, 0], self._d[:, 1]
        self._sq2 = np.zeros((n, 2))
        self._sq = np.zeros(n)
        self._v_col = self._v[:, None]
        k = 1.0 / self.dt
        self._scale = self._free[:, None] * np.array([k, k, k * self._moment])
        # The state as read alternates between two arrays (the last step's is needed for the
        # path length), each with the views the drive reads: heading, (vx, vy) and w.
        self._states = (np.zeros((n, 6)), np.zeros((n, 6)))
        self._views = tuple((b[:, 0], b[:, 3:5], b[:, 5]) for b in self._states)
        self._which = 0
        self._moved = np.zeros((n, 2))
        self._step_dist = np.zeros(n)
        self._back = np.zeros(n, dtype=bool)  # the compiled lone check's masks
        self._far = np.zeros(n, dtype=bool)

    def _map_rows(self) -> None:
        """Which batch row holds which robot in the space (the native order changes when
        bodies come, go or change type)."""
        self._ids.get()
        ids = self._ids.ints()
        if self._kernels is not None:
            (self._in_robots, self._in_rows, self._out_robots, self._drive_in,
             self._drive_rows) = self._kernels["map_rows"](
                ids, self._inside, self._docked, self._body_id_arr)  # fmt: skip
        else:
            order = np.argsort(ids, kind="stable")
            self._in_robots = np.flatnonzero(self._inside)
            robot_ids = self._body_id_arr[self._in_robots]
            self._in_rows = order[np.searchsorted(ids, robot_ids, sorter=order)].astype(np.intp)
            self._out_robots = np.flatnonzero(~self._inside)
            # Docked robots are static: the wheels drive only the free ones' rows.
            driven = ~self._docked[self._in_robots]
            self._drive_in = self._in_robots[driven]
            self._drive_rows = self._in_rows[driven]
        self._all_inside = len(self._in_robots) == self.n
        self._out = np.zeros((len(ids), 3))
        self._write.buffer.set_float_buf(self._out.reshape(-1))
        self._nrows = len(ids)

    def _read_bodies(self, moved: bool, coasted: bool = False) -> None:
        """Robot rows (angle, x, y, vx, vy, w) from one batch read, and for the robots
        outside the space their own step if the world ``moved`` (already in the next rows,
        path length included, if ``coasted``); path length accumulates."""
        self._read.get()
        rows = self._read.floats().reshape(self._nrows, 6)
        which = 1 - self._which
        new = self._states[which]  # never the last step's state
        k = self._kernels
        if k is not None:
            if not moved:  # a relayout: robots outside stay where they are
                k["hold_still"](self._state, self._out_robots, new)
            elif not coasted:
                self._start_coast_inline(new)
            k["gather"](rows, self._in_rows, self._in_robots, self._state, new, self._free,
                        self._dist)  # fmt: skip
        else:
            self._read_numpy(rows, new, moved)
        self._state = new
        self._which = which
        self._state_views = self._views[which]
        self._pose_cache = None

    def _start_coast_inline(self, new: np.ndarray) -> None:
        """The compiled coast of the robots outside, here (a step's read without the one
        ``step`` started)."""
        assert self._kernels is not None
        self._kernels["coast"](*self._coast_args(new))

    def _coast_args(self, new: np.ndarray) -> tuple[Any, ...]:
        """The compiled coast's arguments: from this state into ``new``."""
        return (self._state, new, self._force, self._out_robots, self._h, 1.0 / self._moment,
                self.substeps, self._free, self._dist)  # fmt: skip

    def _read_numpy(self, rows: np.ndarray, new: np.ndarray, moved: bool) -> None:
        """``_read_bodies`` in numpy (a small swarm: a few calls on few rows)."""
        if len(self._out_robots):
            new[self._in_robots] = rows[self._in_rows]
            out = self._out_robots
            new[out] = self._coast(out) if moved else self._state[out]
        else:  # every robot inside, in robot order
            rows.take(self._in_rows, axis=0, out=new)
        d = self._moved
        np.subtract(new[:, 1:3], self._state[:, 1:3], out=d)
        d *= d  # the same products and sum as einsum("ij,ij->i"), without its parsing
        dist = np.add(d[:, 0], d[:, 1], out=self._step_dist)
        np.sqrt(dist, out=dist)
        if self._any_docked:
            dist *= self._free
        self._dist += dist

    def contacts(self) -> np.ndarray:
        """(k, 2) pairs (i, j) of bodies in contact during the last step, sorted: robot pairs
        as i < j, and (i, -1) for robot i touching a wall, an obstacle or anything else."""
        return self._contacts.pairs()

    # ------------------------------------------------------------------ organism
    def dock(self, i: int, x: float, y: float, phi: float) -> None:
        """Fix robot i at this exact pose as part of the organism (static, exact lattice pose)."""
        body = self._bodies[i]
        if not self._inside[i]:  # a module is always there to be touched
            self._enter(i)
            self._inside[i] = True
        if not self._docked[i]:
            body.velocity = (0.0, 0.0)
            body.angular_velocity = 0.0
            body.body_type = pymunk.Body.STATIC
        body.position = (float(x), float(y))
        body.angle = float(phi)
        self._space.reindex_shapes_for_body(body)
        self._docked[i] = True
        self._any_docked = True
        self._free[i] = 0.0
        self._state[i] = (float(phi), x, y, 0.0, 0.0, 0.0)
        self._pose_cache = None
        self._v[i] = 0.0
        self._w[i] = 0.0
        self._dirty = True

    def undock(self, i: int) -> None:
        """Free robot i again (dynamic, at rest, wheels stopped)."""
        if not self._docked[i]:
            return
        body = self._bodies[i]
        body.body_type = pymunk.Body.DYNAMIC
        body.mass = 1.0
        body.moment = self._moment
        body.velocity = (0.0, 0.0)
        body.angular_velocity = 0.0
        self._docked[i] = False
        self._free[i] = 1.0
        self._aimed[i] = 0.0
        self._hold[i] = 0.0
        self._any_docked = bool(self._docked.any())
        self._dirty = True
