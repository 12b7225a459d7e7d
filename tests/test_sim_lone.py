"""Lone robots outside the space: never where a contact could be missed, moved to the bit as
the space moves them, and the neighbour kernel against the plain distance matrix."""

from __future__ import annotations

import math

import numpy as np

from shapec.sim import lone
from shapec.sim.world import LONE_MIN, World


def _radius(w: World) -> float:
    return (w.body - 2.0 * w.skin) / math.sqrt(2.0) + w.skin


def test_a_lone_robot_moves_to_the_bit_as_in_the_space() -> None:
    # Far from everything, the robot is outside the space in one world and in it in the
    # other: the numpy coast must be chipmunk's integration, float op for float op.
    worlds = [World(40, 40, lone=True), World(40, 40, lone=False)]
    rng = np.random.default_rng(4)
    for w in worlds:
        w.add_robot(20.0, 20.0, 0.3)
    for s in range(120):
        if s % 7 == 0:
            v, turn = rng.uniform(-1.0, 2.0, 1), rng.uniform(-1.5, 1.5, 1)
        for w in worlds:
            w.set_velocity(v, turn)
            w.step()
    assert not worlds[0]._inside[0] and worlds[1]._inside[0]
    assert np.array_equal(worlds[0].poses(), worlds[1].poses())
    assert np.array_equal(worlds[0].velocities(), worlds[1].velocities())
    assert np.array_equal(worlds[0].distance_travelled(), worlds[1].distance_travelled())


def test_no_robot_outside_the_space_is_within_reach_of_anything() -> None:
    # A crowd driven blindly, walls included: after every step each robot near another one
    # or a wall (closer than the squares' circumradii allow without touching) is inside.
    side = 24.0
    w = World(side, side, lone=True)
    rng = np.random.default_rng(9)
    g = 7
    w.add_robots([(2.0 + 3.2 * (k % g), 2.0 + 3.2 * (k // g), float(rng.uniform(-3, 3)))
                  for k in range(g * g)])  # fmt: skip
    w.dock(24, *w.poses()[24])
    r = _radius(w)
    outside_seen = 0
    for s in range(300):
        if s % 15 == 0:
            w.set_velocity(rng.uniform(0.5, 3.0, w.n), rng.uniform(-1.0, 1.0, w.n))
        w.step()
        xy = w.poses()[:, :2]
        d = np.hypot(xy[:, None, 0] - xy[None, :, 0], xy[:, None, 1] - xy[None, :, 1])
        np.fill_diagonal(d, np.inf)
        wall = np.minimum(np.minimum(xy[:, 0], side - xy[:, 0]),
                          np.minimum(xy[:, 1], side - xy[:, 1]))  # fmt: skip
        touchable = (d.min(axis=1) < 2.0 * r) | (wall < r)
        assert w._inside[touchable].all()
        outside_seen += int((~w._inside).sum())
    assert outside_seen > 0  # the mechanism was exercised
    assert w._inside[24]  # a docked module stays in the space
    assert w.max_overlap() < 0.1


def test_lone_robots_leave_the_space_by_default_only_in_a_big_swarm() -> None:
    small, big = World(100, 100), World(400, 400)
    small.add_robots([(5.0 + 3.0 * (k % 30), 5.0 + 3.0 * (k // 30), 0.0) for k in range(30)])
    big.add_robots([(2.0 + 3.0 * (k % 130), 2.0 + 3.0 * (k // 130), 0.0)
                    for k in range(LONE_MIN + 1)])  # fmt: skip
    for w in (small, big):
        w.step()
    assert small._inside.all()
    assert not big._inside.all()


def test_the_cell_kernel_finds_the_same_nearest_distances() -> None:
    rng = np.random.default_rng(2)
    for n, density in ((lone.PAIRWISE_MAX + 1, 0.3), (3000, 0.04)):
        xy = rng.uniform(0.0, math.sqrt(n / density), (n, 2))
        got = lone._nearest(xy, 2.3)
        d = np.hypot(xy[:, None, 0] - xy[None, :, 0], xy[:, None, 1] - xy[None, :, 1])
        np.fill_diagonal(d, np.inf)
        best = d.min(axis=1)
        want = np.where(best <= 2.3, best, np.inf)
        assert np.array_equal(np.isinf(got), np.isinf(want))
        assert np.allclose(got[np.isfinite(got)], want[np.isfinite(want)], rtol=0, atol=1e-12)
