"""Sensor models on hand-built poses."""

from __future__ import annotations

import math

import numpy as np
import pytest

from shapec.sim import sensing


def test_proximity_one_and_all() -> None:
    poses = np.array([[0.0, 0.0, 0.0], [2.0, 0.0, 0.0], [0.0, 1.0, math.pi / 2], [9, 9, 0]])
    d, b = sensing.proximity(poses, 0, 3.0)
    assert d.tolist() == [math.inf, 2.0, 1.0, math.inf]
    assert b[1] == pytest.approx(0.0)
    assert b[2] == pytest.approx(math.pi / 2)  # to the left
    dd, bb = sensing.proximity(poses, None, 3.0)
    assert dd.shape == (4, 4)
    assert np.array_equal(dd[0], d)
    # Robot 2 faces +y: robot 0 is straight behind it.
    assert abs(bb[2, 0]) == pytest.approx(math.pi)
    assert dd[2, 2] == math.inf


def test_nearest_matches_proximity() -> None:
    rng = np.random.default_rng(4)
    poses = np.column_stack([rng.uniform(0, 10, (30, 2)), rng.uniform(-3, 3, 30)])
    j, d, b = sensing.nearest(poses, 2.5)
    dd, bb = sensing.proximity(poses, None, 2.5)
    for i in range(30):
        if np.isinf(dd[i]).all():
            assert j[i] == -1 and d[i] == math.inf
        else:
            k = int(np.argmin(dd[i]))
            assert j[i] == k
            assert d[i] == pytest.approx(dd[i, k])
            assert b[i] == pytest.approx(bb[i, k])
    jr, dr, _ = sensing.nearest(poses, 2.5, rows=np.array([3, 7]))
    assert dr.tolist() == [d[3], d[7]]
    assert jr.tolist() == [j[3], j[7]]


def test_beacon_half_disc() -> None:
    beacon = np.array([0.0, 0.5])
    normal = math.pi / 2  # the docking side faces +y
    robots = np.array(
        [[0.0, 4.0], [6.0, 0.6], [6.0, 0.4], [0.0, 7.6], [-3.0, 3.0], [0.0, -2.0], [6.9, 0.5]]
    )
    got = sensing.in_beacon_sector(robots, beacon, normal)
    assert got.tolist() == [True, True, False, False, True, False, True]
    narrow = sensing.in_beacon_sector(robots, beacon, normal, 7.0, math.radians(30))
    assert narrow.tolist() == [True, False, False, False, False, False, False]
    assert bool(sensing.in_beacon_sector(np.array([0.0, 3.0]), beacon, normal))


def test_sides_docking_pose_and_goal() -> None:
    seed = np.array([5.0, 5.0, math.pi / 2])  # lattice heading 0: front to +y
    assert sensing.side_point(seed, 0) == pytest.approx([5.0, 5.5])
    assert sensing.side_point(seed, 1) == pytest.approx([5.5, 5.0])  # R is east
    child = sensing.docking_pose(seed, 2)  # on the back side, facing the seed (north)
    assert child == pytest.approx([5.0, 4.0, math.pi / 2])
    assert sensing.approach_goal(seed, 3) == pytest.approx([3.0, 5.0])  # L is west
    assert sensing.side_angle(0.0, np.arange(4)) == pytest.approx(
        [0.0, -math.pi / 2, -math.pi, math.pi / 2]
    )


def test_robot_frame_is_the_thesis_px_py() -> None:
    pose = np.array([1.0, 1.0, math.pi / 2])
    local = sensing.to_robot_frame(pose, np.array([[1.0, 3.0], [0.0, 1.0]]))
    assert local == pytest.approx(np.array([[2.0, 0.0], [0.0, 1.0]]))


def test_wall_distance_and_bearing() -> None:
    poses = np.array([[1.0, 5.0, 0.0], [8.0, 9.5, 0.0], [5.0, 0.5, math.pi / 2]])
    d, b = sensing.wall_distance(poses, 10.0, 10.0)
    assert d.tolist() == [1.0, 0.5, 0.5]
    assert abs(b[0]) == pytest.approx(math.pi)  # west wall behind
    assert b[1] == pytest.approx(math.pi / 2)  # north wall to the left
    assert abs(b[2]) == pytest.approx(math.pi)  # facing north, south wall behind


def test_obstacle_distance() -> None:
    square = np.array([[4.0, 4.0], [6.0, 4.0], [6.0, 6.0], [4.0, 6.0]])
    poses = np.array([[1.0, 5.0, 0.0], [5.0, 5.0, 0.0], [7.0, 7.0, math.pi]])
    d, b = sensing.obstacle_distance(poses, [square])
    assert d == pytest.approx([3.0, 0.0, math.sqrt(2)])
    assert b[0] == pytest.approx(0.0)
    assert b[2] == pytest.approx(math.pi / 4)  # heading west, the corner is to its left
    d0, _ = sensing.obstacle_distance(poses, [])
    assert np.isinf(d0).all()
