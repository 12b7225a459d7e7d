"""The pymunk world: driving, collisions, walls, docking, bookkeeping."""

from __future__ import annotations

import math

import numpy as np
import pytest

from shapec.sim.world import World

OVERLAP_TOL = 0.1


def run(world: World, seconds: float) -> None:
    for _ in range(round(seconds / world.dt)):
        world.step()


def test_straight_drive_moves_v_times_t() -> None:
    w = World(30, 10)
    w.add_robot(2.0, 5.0, 0.0)
    w.set_wheels(np.array([0.85]), np.array([0.85]))  # forward speed 1.7
    run(w, 4.0)
    x, y, phi = w.poses()[0]
    # One step of acceleration lag at most.
    assert x - 2.0 == pytest.approx(1.7 * 4.0, abs=1.7 * w.dt + 1e-6)
    assert y == pytest.approx(5.0, abs=1e-6)
    assert phi == pytest.approx(0.0, abs=1e-6)
    assert w.distance_travelled()[0] == pytest.approx(x - 2.0, rel=1e-9)
    assert not w.bumped()[0]


def test_turn_rate_and_heading_wrap() -> None:
    w = World(10, 10)
    w.add_robot(5.0, 5.0, 3.0)
    w.set_wheels(np.array([0.5]), np.array([-0.5]))  # turn rate 1 rad/s, no translation
    run(w, 1.0)
    x, y, phi = w.poses()[0]
    expected = (3.0 + 1.0 + math.pi) % (2 * math.pi) - math.pi
    assert phi == pytest.approx(expected, abs=0.06)
    assert -math.pi <= phi < math.pi
    assert (x, y) == pytest.approx((5.0, 5.0), abs=1e-6)


def test_wheel_speeds_are_clipped() -> None:
    w = World(60, 10, max_speed=2.0)
    w.add_robot(2.0, 5.0, 0.0)
    w.set_wheels(np.array([5.0]), np.array([5.0]))
    assert w.commands()[0][0] == 2.0
    run(w, 2.0)
    assert w.poses()[0, 0] - 2.0 <= 2.0 * 2.0 + 1e-9


def test_head_on_robots_block_without_overlap() -> None:
    w = World(20, 10)
    w.add_robot(4.0, 5.0, 0.0)
    w.add_robot(10.0, 5.1, math.pi)
    w.set_velocity(np.array([3.0, 3.0]), np.zeros(2))
    run(w, 3.0)
    p = w.poses()
    assert p[0, 0] < p[1, 0]  # nobody passed through
    assert p[1, 0] - p[0, 0] > 1.0 - OVERLAP_TOL
    assert w.max_overlap() < OVERLAP_TOL
    assert w.bumped().all()
    normals = w.bump_normals()
    assert normals[0, 0] > 0.9 and normals[1, 0] < -0.9  # each points toward the other
    assert {tuple(c) for c in w.contacts()} == {(0, 1)}


def test_moving_robot_pushes_a_free_one() -> None:
    w = World(20, 10)
    w.add_robot(4.0, 5.0, 0.0)
    w.add_robot(6.0, 5.0, 0.0)
    # Robot 1 drives slowly ahead; robot 0 catches up and they move on together.
    w.set_velocity(np.array([2.0, 0.5]), np.zeros(2))
    run(w, 3.0)
    p = w.poses()
    assert p[1, 0] > 6.0 + 0.5 * 3.0 + 0.3  # robot 0 pushed it faster than it drove
    assert w.max_overlap() < OVERLAP_TOL


def test_docked_robot_stays_exactly_put_under_pushes() -> None:
    w = World(20, 20)
    seed = w.add_robot(10.3, 9.8, 0.4)
    w.dock(seed, 10.0, 10.0, 0.0)
    for x, y, phi in ((7.0, 10.0, 0.0), (13.0, 10.2, math.pi), (10.0, 7.0, math.pi / 2)):
        w.add_robot(x, y, phi)
    w.set_velocity(np.full(4, 3.0), np.zeros(4))
    run(w, 4.0)
    assert tuple(w.poses()[seed]) == (10.0, 10.0, 0.0)
    assert w.docked().tolist() == [True, False, False, False]
    assert w.distance_travelled()[seed] == 0.0
    assert w.max_overlap() < OVERLAP_TOL
    assert w.bumped()[seed]


def test_undocked_robot_drives_again() -> None:
    w = World(20, 20)
    w.add_robot(5.0, 5.0, 0.0)
    w.dock(0, 5.0, 5.0, 0.0)
    w.set_velocity(np.array([1.0]), np.zeros(1))
    run(w, 1.0)
    assert w.poses()[0, 0] == 5.0
    w.undock(0)
    w.set_velocity(np.array([1.0]), np.zeros(1))
    run(w, 1.0)
    assert w.poses()[0, 0] == pytest.approx(6.0, abs=0.06)
    assert not w.docked()[0]


def test_walls_contain_robots() -> None:
    w = World(8, 6)
    rng = np.random.default_rng(3)
    for k in range(6):
        w.add_robot(1.5 + 2.0 * (k % 3), 2.0 + 2.0 * (k // 3), float(rng.uniform(-3.0, 3.0)))
    for _ in range(30):
        w.set_velocity(rng.uniform(1.0, 3.0, 6), rng.uniform(-1.0, 1.0, 6))
        run(w, 0.5)
        assert w.inside_arena(tol=OVERLAP_TOL).all()
    assert w.max_overlap() < OVERLAP_TOL


def test_obstacle_polygon_blocks() -> None:
    wall = np.array([[6.0, 0.0], [7.0, 0.0], [7.0, 10.0], [6.0, 10.0]])
    w = World(20, 10, obstacles=[wall])
    w.add_robot(3.0, 5.0, 0.0)
    w.set_velocity(np.array([2.0]), np.zeros(1))
    run(w, 3.0)
    assert w.poses()[0, 0] == pytest.approx(5.5, abs=OVERLAP_TOL)
    assert w.bumped()[0]
    assert w.contacts().tolist() == [[0, -1]]


def test_concave_obstacle_is_decomposed() -> None:
    ell = np.array([[5, 5], [9, 5], [9, 6], [6, 6], [6, 9], [5, 9]], dtype=float)
    w = World(15, 15, obstacles=[ell])
    # Into the notch of the L: a convex hull would block it at x = 9 - 0.5 ... it must get in.
    w.add_robot(12.0, 8.0, math.pi)
    w.set_velocity(np.array([2.0]), np.zeros(1))
    run(w, 4.0)
    assert w.poses()[0, 0] == pytest.approx(6.5, abs=OVERLAP_TOL)


def test_same_inputs_same_run_bit_for_bit() -> None:
    def once() -> np.ndarray:
        w = World(15, 15)
        rng = np.random.default_rng(7)
        for k in range(12):
            w.add_robot(2 + (k % 4) * 3, 2 + (k // 4) * 3, rng.uniform(-3, 3))
        w.dock(5, 5.0, 5.0, 0.0)
        for s in range(200):
            if s % 10 == 0:
                w.set_wheels(rng.uniform(-0.3, 1.2, 12), rng.uniform(-0.3, 1.2, 12))
            w.step()
        return np.hstack([w.poses(), w.distance_travelled()[:, None]])

    assert np.array_equal(once(), once())


def test_bad_arguments() -> None:
    with pytest.raises(ValueError):
        World(0, 5)
    with pytest.raises(ValueError):
        World(5, 5, obstacles=[np.zeros((2, 2))])


def test_bump_clears_once_robots_separate() -> None:
    w = World(20, 10)
    w.add_robot(4.0, 5.0, 0.0)
    w.add_robot(5.2, 5.0, 0.0)
    w.set_velocity(np.array([1.0, 0.0]), np.zeros(2))
    run(w, 0.3)
    assert w.bumped().all()
    w.set_velocity(np.array([-2.0, 0.0]), np.zeros(2))
    w.step()  # pymunk still caches the pair's arbiter, without contact points
    assert not w.bumped().any()
    assert len(w.contacts()) == 0
    assert not w.bump_normals().any()


def test_robot_outside_the_arena_is_refused() -> None:
    with pytest.raises(ValueError):
        World(5, 5).add_robot(6.0, 1.0, 0.0)


def test_docking_against_a_docked_robot_is_no_overlap() -> None:
    # A robot pushed into a docked one and then docked beside it: two static bodies whose
    # contact is no overlap (see test_sim_regressions for the stale-arbiter case).
    w = World(20, 20)
    w.add_robot(10.0, 10.0, 0.0)
    w.add_robot(11.5, 10.0, math.pi)
    w.dock(0, 10.0, 10.0, 0.0)
    w.set_wheels(np.array([0.0, 0.5]), np.array([0.0, 0.5]))
    run(w, 1.0)
    assert w.bumped()[1]
    w.dock(1, 11.0, 10.0, math.pi)
    run(w, 2.0)
    assert w.max_overlap() < OVERLAP_TOL


@pytest.mark.parametrize("lateral, yaw_deg", [(0.0, 0.0), (0.008, 0.0), (0.0, 1.0)])
def test_a_robot_drives_straight_into_a_slot_one_cell_wide(lateral: float, yaw_deg: float) -> None:
    # A notch: the cells beside the docking cell are docked modules. A body narrower than
    # the lattice pitch (the DAM's 0.98) drives straight in; the former default, 1.04 wide with
    # its skin, meets both neighbours at the mouth and stays there.
    def drive_in(body: float | None) -> float:
        w = World(10, 10, body=body)
        for x in (4.0, 6.0):
            i = w.add_robot(x, 5.0, math.pi / 2)
            w.dock(i, x, 5.0, math.pi / 2)
        robot = w.add_robot(5.0 + lateral, 7.5, -math.pi / 2 + math.radians(yaw_deg))
        for _ in range(round(3.0 / w.dt)):
            w.set_velocity(np.array([0.0, 0.0, 1.0]), np.array([0.0, 0.0, 0.0]))
            w.step()
        assert w.max_overlap() < OVERLAP_TOL
        return float(w.poses()[robot][1])

    assert drive_in(0.98) == pytest.approx(5.0 - 0.5, abs=0.1)  # through the slot and beyond
    assert drive_in(None) > 5.5  # jammed at the mouth (the neighbours' faces end at 5.5)


def test_a_robot_drives_flush_along_a_docked_row_without_touching_it() -> None:
    # A lane: the lattice row beside a docked row. The 0.98 body passes it straight without a
    # contact; the former 1.04 one rubs the modules and their corners tilt it.
    def drive_along(body: float | None) -> tuple[float, float, int]:
        w = World(14, 10, body=body)
        for x in range(3, 10):
            i = w.add_robot(float(x), 4.0, math.pi / 2)
            w.dock(i, float(x), 4.0, math.pi / 2)
        robot = w.add_robot(1.5, 5.0, 0.0)
        n = w.n
        v = np.zeros(n)
        v[robot] = 1.0
        bumps = 0
        for _ in range(round(9.0 / w.dt)):
            w.set_velocity(v, np.zeros(n))
            w.step()
            bumps += int(w.bumped()[robot])
        x, _y, phi = w.poses()[robot]
        return float(x), abs(float(phi)), bumps

    x, tilt, bumps = drive_along(0.98)
    assert x > 10.0 and tilt < 1e-9 and bumps == 0
    x, tilt, bumps = drive_along(None)
    assert bumps > 0 and tilt > math.radians(1.0)


def test_the_direct_native_step_is_the_space_step() -> None:
    """World.step calls the native step straight when nothing is queued; through pymunk's
    Space.step (what runs when something is) the same robots move bit for bit alike."""
    worlds = [World(12, 12), World(12, 12)]
    for w in worlds:
        w.add_robots([(3.0, 6.0, 0.0), (5.2, 6.1, math.pi), (9.0, 3.0, 1.0)])
        w.set_velocity(np.array([1.7, 1.7, 1.0]), np.array([0.0, 0.3, -1.0]))
    slow = worlds[1]
    slow._space.add_post_step_callback(lambda space, key: None, "never queued by the world")
    for _ in range(120):
        for w in worlds:
            w.step()
        # The callback runs once and is dropped: queue it again for every step.
        slow._space.add_post_step_callback(lambda space, key: None, "never queued by the world")
    assert np.array_equal(worlds[0].poses(), slow.poses())
    assert np.array_equal(worlds[0].distance_travelled(), slow.distance_travelled())
    assert worlds[0].max_overlap() == slow.max_overlap()


def test_kept_drive_buffers_survive_an_empty_world_and_a_growing_swarm() -> None:
    # The drive and the state read keep their arrays from one relayout to the next: a world
    # without robots must step, robots added later must drive, and what the world handed out
    # before a step must not change under the next one.
    w = World(10, 10)
    w.step()
    w.add_robot(2.0, 5.0, 0.0)
    w.set_velocity(np.array([1.0]), np.array([0.0]))
    run(w, 0.5)
    before, poses = w.positions(), w.pose_view()
    w.add_robot(8.0, 5.0, math.pi)
    w.set_velocity(np.array([1.0, 1.0]), np.array([0.0, 0.0]))
    run(w, 0.5)
    assert before[0, 0] == pytest.approx(2.5, abs=0.05)
    assert poses[0, 0] == before[0, 0]
    assert w.positions()[0, 0] == pytest.approx(3.0, abs=0.05)
    assert w.positions()[1, 0] == pytest.approx(7.5, abs=0.05)
