"""The lattice geometry recruits and recruiters use (the docking face, approach goal and dock
pose of a side) and the thesis' robot frame, on hand-checked numbers."""

from __future__ import annotations

import math

import pytest

from shapec.formers.dam.geometry import side_geometry, to_robot_frame


def test_side_geometry_of_the_seed() -> None:
    # The seed at (5, 5) with lattice heading 0 faces north (+y); sides clockwise F R B L.
    face, normal, goal, dock = side_geometry(5.0, 5.0, 0, 0, 1.0)
    assert face == (5.0, 5.5) and normal == pytest.approx(math.pi / 2)
    assert goal == pytest.approx((5.0, 7.0, -math.pi / 2))  # 1 size in front, facing the face
    assert dock == pytest.approx((5.0, 6.0, -math.pi / 2))
    face, normal, _, _ = side_geometry(5.0, 5.0, 0, 1, 1.0)  # R is east
    assert face == (5.5, 5.0) and normal == pytest.approx(0.0)
    _, _, _, dock = side_geometry(5.0, 5.0, 0, 2, 1.0)  # on the back, facing the seed (north)
    assert dock == pytest.approx((5.0, 4.0, math.pi / 2))
    _, _, goal, _ = side_geometry(5.0, 5.0, 0, 3, 1.0)  # L is west
    assert goal[:2] == pytest.approx((3.0, 5.0))
    _, _, goal, _ = side_geometry(5.0, 5.0, 1, 0, 0.5)  # a module facing east: F is east
    assert goal[:2] == pytest.approx((6.5, 5.0))


def test_robot_frame_is_the_thesis_px_py() -> None:
    pose = (1.0, 1.0, math.pi / 2)
    assert to_robot_frame(pose, 1.0, 3.0) == pytest.approx((2.0, 0.0))  # straight ahead
    assert to_robot_frame(pose, 0.0, 1.0) == pytest.approx((0.0, 1.0))  # to the left
