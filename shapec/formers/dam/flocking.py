"""Flocking and Recover, vectorised: every robot in them at once, each row from that robot's
own inputs only (numpy up to ``KERNEL_ABOVE`` robots, above one compiled loop,
``shapec.formers.dam.kernels``, the same bits).

Flocking drives ahead with a random turn that changes now and then; a robot or surface ahead
within the reaction distance, a bump or MSG-Expelling sends it to Recover, which turns away
(backing straight off first when pressed against something) until the front is clear; after
turning away from a passive wall it may follow it for a while. ``Flocking`` is that part of
``SwarmController``.
"""

from __future__ import annotations

import math

import numpy as np

from shapec.formers.dam import kernels
from shapec.formers.dam.config import DamConfig
from shapec.formers.dam.fsm import FLOCKING, RECOVER, Actions, SensorFrame
from shapec.formers.dam.streams import Streams
from shapec.lattice import wrap_array
from shapec.sim import sensing
from shapec.sim.compiled import loaded as kernels_loaded


class Flocking:
    """The common states of a ``SwarmController`` (the arrays are the controller's)."""

    cfg: DamConfig
    streams: Streams
    state: np.ndarray
    turn: np.ndarray
    recover_dir: np.ndarray
    recover_t0: np.ndarray
    by_wall: np.ndarray
    follow_until: np.ndarray
    follow_side: np.ndarray
    grace_until: np.ndarray
    reverse_until: np.ndarray

    n: int
    _flock_params: np.ndarray | None = None
    _pre_base: int | None = None  # the stream block the values below were derived from
    _pre_change: np.ndarray
    _pre_turn: np.ndarray

    def _flock_and_recover(self, t: float, tick: int, sensors: SensorFrame, act: Actions) -> None:
        col = self.streams.column(tick)  # every tick: the blocks are drawn as they always were
        if self.n <= KERNEL_ABOVE and not kernels_loaded():
            self._flock_numpy(t, tick, col, sensors, act)
            return
        params = self._flock_params
        if params is None:
            params = self._flock_params = kernels.flock_params(self.cfg)
        kernels.flock_and_recover(
            t, col, self.state,
            (self.turn, self.recover_dir, self.recover_t0, self.by_wall, self.follow_until,
             self.follow_side, self.grace_until, self.reverse_until),
            (sensors.near_dist, sensors.near_bearing, sensors.wall_dist, sensors.wall_bearing,
             sensors.module_dist, sensors.module_bearing, sensors.bumped, sensors.bump_bearing),
            act.v, act.w, params,
        )  # fmt: skip

    def _block_values(self) -> None:
        """The random turn changes of the stream block held, for all its ticks at once
        (``(block, N)``: a tick's row is contiguous): whether robot i changes its turn at
        that tick, and to what (the same expressions, element for element)."""
        c = self.cfg
        held = self.streams.held()
        self._pre_change = np.ascontiguousarray(
            (held[:, :, 0] < c.control_period / c.flock_turn_change).T
        )
        self._pre_turn = np.ascontiguousarray(((2.0 * held[:, :, 1] - 1.0) * c.flock_turn).T)
        self._pre_base = self.streams.base

    # Masked writes go in place (``arr[mask] = x``, ``np.copyto(..., where=mask)``), a branch
    # runs only when its mask holds a robot (``count_nonzero``: a quarter of ``any``'s cost),
    # and the commands are written once per state: at 30 robots each numpy call costs more than
    # its arithmetic, and most ticks change few robots' state. Every value is the same
    # expression as the plain masked form (the same operations, in the same order), and the
    # same as the kernel's.
    def _flock_numpy(
        self, t: float, tick: int, col: np.ndarray, sensors: SensorFrame, act: Actions
    ) -> None:
        c = self.cfg
        st = self.state
        flock = st == FLOCKING
        rec = st == RECOVER
        if not _any(flock) and not _any(rec):
            return
        if self._pre_base != self.streams.base:
            self._block_values()
        k = tick - self.streams.base
        change = self._pre_change[k] & flock
        if _any(change):
            np.copyto(self.turn, self._pre_turn[k], where=change)
        # Just out of Recover, only robots very close count: a boxed-in robot drives out.
        reach = np.where(t < self.grace_until, c.grace_distance, c.reaction_distance)
        robot_ahead = sensors.near_dist < reach
        robot_ahead &= np.abs(sensors.near_bearing) < HALF_PI
        # Static surfaces: the passive ones (walls, obstacles) and the docked modules, which a
        # robot avoids alike but tells apart (a module answers with its own IR).
        module_closer = sensors.module_dist < sensors.wall_dist
        surface_d = np.where(module_closer, sensors.module_dist, sensors.wall_dist)
        surface_b = np.where(module_closer, sensors.module_bearing, sensors.wall_bearing)
        surface_ahead = surface_d < c.wall_reaction
        surface_ahead &= np.abs(surface_b) < HALF_PI
        threat = robot_ahead | surface_ahead
        enter = threat | sensors.bumped
        enter &= flock
        if _any(enter):
            b = np.where(
                robot_ahead,
                sensors.near_bearing,
                np.where(surface_ahead, surface_b, sensors.bump_bearing),
            )
            np.copyto(self.recover_dir, np.where(b >= 0, -1.0, 1.0), where=enter)
            self.recover_t0[enter] = t
            # Only a passive wall is followed afterwards: running along the organism would
            # fill the lanes its recruits need.
            wall_ahead = surface_ahead & ~module_closer
            np.copyto(self.by_wall, wall_ahead & ~robot_ahead, where=enter)
            self.follow_until[enter] = -1.0
            st[enter] = RECOVER
            flock ^= enter  # enter lies within flock
            rec |= enter
        n_rec = _any(rec)
        if n_rec:
            # Turning time: a back-off (below) does not count, or a robot that bumped into a
            # notch's mouth backs off, sees nothing ahead and drives in again, for minutes.
            turned = t - np.maximum(self.recover_t0, self.reverse_until)
            done = np.greater(turned >= c.recover_min, threat)  # and not threatened
            done |= t - self.recover_t0 >= c.recover_max
            done &= rec
            if _any(done):
                st[done] = FLOCKING
                self.grace_until[done] = t + c.recover_grace
                if c.wall_follow > 0:
                    follow = done & self.by_wall
                    if _any(follow):
                        until = t + col[:, 2] * c.wall_follow  # a random follow time
                        np.copyto(self.follow_until, until, where=follow)
                        side = np.where(sensors.wall_bearing >= 0, 1.0, -1.0)
                        np.copyto(self.follow_side, side, where=follow)
                rec ^= done  # done lies within rec
                n_rec = _any(rec)
        v, w = act.v, act.w
        if _any(flock):
            v[flock] = c.flock_speed
            np.copyto(w, self.turn, where=flock)
            if c.wall_follow > 0:
                self._follow_walls(t, flock, sensors, act)
        if n_rec:
            v[rec] = c.recover_speed
            np.copyto(w, self.recover_dir * c.max_turn * 0.8, where=rec)
            # A square pressed against something ahead cannot turn (its corners would have
            # to pass through it): back straight off first, or it stays wedged there for
            # minutes.
            wedged = rec & sensors.bumped
            if _any(wedged):
                wedged &= np.abs(sensors.bump_bearing) < HALF_PI
                wedged &= t >= self.reverse_until
                if _any(wedged):
                    self.reverse_until[wedged] = t + c.recover_backoff
            back = t < self.reverse_until
            back &= rec
            if _any(back):
                v[back] = -0.5 * c.align_speed
                w[back] = 0.0

    def _follow_walls(
        self, t: float, flock: np.ndarray, sensors: SensorFrame, act: Actions
    ) -> None:
        """Wall following: a Flocking robot that has just turned away from a passive surface
        (arena wall or obstacle, never an organism module) keeps it beside it at
        ``wall_follow_distance`` until its random follow time is over (or it loses the
        surface), steering on its own proximity reading only: the surface's bearing held at
        +-90 degrees, its distance at the set one."""
        c = self.cfg
        follow = t < self.follow_until
        follow &= flock
        if not _any(follow):
            return
        follow &= sensors.wall_dist < 2.0 * c.wall_follow_distance
        few = np.flatnonzero(follow)
        if len(few) == 0:
            return
        if len(few) <= _FEW:
            self._follow_few(few.tolist(), sensors, act)
            return
        side = self.follow_side
        heading_error = wrap_array(sensors.wall_bearing - side * HALF_PI)
        w = c.wall_follow_gain * heading_error
        w = w + side * c.wall_follow_gain_d * (sensors.wall_dist - c.wall_follow_distance)
        np.copyto(act.w, np.minimum(np.maximum(w, -c.max_turn), c.max_turn), where=follow)

    def _follow_few(self, few: list[int], sensors: SensorFrame, act: Actions) -> None:
        """``_follow_walls``' turn for a few robots, in Python floats: the same IEEE operations
        in the same order as its numpy expressions (Python's float ``%`` is numpy's
        ``remainder`` to the bit, and ``min``/``max`` pass a NaN on as ``minimum``/``maximum``
        do), without a dozen numpy calls over all robots for two or three of them."""
        c = self.cfg
        gain, gain_d = c.wall_follow_gain, c.wall_follow_gain_d
        near, top = c.wall_follow_distance, c.max_turn
        bearing, dist, sides, out = (sensors.wall_bearing, sensors.wall_dist, self.follow_side,
                                     act.w)  # fmt: skip
        for i in few:
            side = sides.item(i)
            error = (bearing.item(i) - side * HALF_PI + _PI) % _TWO_PI - _PI  # wrap_array's
            w = gain * error
            w = w + side * gain_d * (dist.item(i) - near)
            out[i] = min(max(w, -top), top)


#: Above this many robots Flocking and Recover run as one compiled kernel (numba is loaded by
#: the sensing of those swarms anyway; below, its import and first load, about 0.9 s of CPU,
#: cost more than a short run saves), and below too in a process that has loaded the kernels
#: (``shapec.sim.compiled``).
KERNEL_ABOVE = sensing.PAIRWISE_MAX
#: The bearing limit of "ahead" (+-90 degrees).
HALF_PI = np.pi / 2
#: Whether a mask holds a robot (``count_nonzero``: a quarter of ``ndarray.any``'s cost here).
_any = np.count_nonzero
#: Up to this many wall followers their turn is computed in Python floats (``_follow_few``).
_FEW = 8
_PI = math.pi
_TWO_PI = 2.0 * math.pi
