"""MovingAI maps as world obstacles: exact cover, orientation, and robots really blocked."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from shapec.maps import random_map, read_map
from shapec.sim import sensing
from shapec.sim.obstacles import blocked_rectangles, fit_cell_size, map_obstacles
from shapec.sim.world import World

MAP = """type octile
height 4
width 6
map
@@@...
......
..@@..
..@@.T
"""


def test_rectangles_cover_exactly_the_blocked_cells() -> None:
    grid = random_map(17, 11, 0.3, np.random.default_rng(2))
    cover = np.zeros_like(grid.blocked, dtype=int)
    for x0, x1, r0, r1 in blocked_rectangles(grid.blocked):
        cover[r0:r1, x0:x1] += 1
    assert np.array_equal(cover, grid.blocked.astype(int))


def test_map_file_orientation_and_scale(tmp_path: Path) -> None:
    path = tmp_path / "tiny.map"
    path.write_text(MAP)
    grid = read_map(path)
    s = fit_cell_size(grid, 12.0, 10.0)
    assert s == 2.0
    polys = map_obstacles(grid, s)
    # Top-left "@@@" (row 0) lies at the top of the arena; the 2x2 block plus "T" below.
    assert len(polys) == 3
    assert any(np.allclose(p, [[0, 6], [6, 6], [6, 8], [0, 8]]) for p in polys)
    area = sum(abs(sensing_area(p)) for p in polys)
    assert area == pytest.approx(grid.blocked.sum() * s * s)
    inside = [sensing.points_in_polygon(np.array([[1.0, 7.0]]), p)[0] for p in polys]
    assert any(inside)


def sensing_area(p: np.ndarray) -> float:
    x, y = p[:, 0], p[:, 1]
    return 0.5 * float(np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y))


def test_robot_stops_at_a_map_wall(tmp_path: Path) -> None:
    path = tmp_path / "wall.map"
    path.write_text("type octile\nheight 3\nwidth 3\nmap\n.@.\n.@.\n.@.\n")
    grid = read_map(path)
    w = World(9.0, 9.0, obstacles=map_obstacles(grid, 3.0))
    w.add_robot(1.5, 4.5, 0.0)
    w.set_velocity(np.array([2.0]), np.zeros(1))
    for _ in range(60):
        w.step()
    assert w.poses()[0, 0] == pytest.approx(2.5, abs=0.1)  # wall spans x in [3, 6]
    assert w.bumped()[0]


def test_bad_grid() -> None:
    with pytest.raises(ValueError):
        map_obstacles(np.zeros(5, dtype=bool))
