"""The SE2 lattice approach planner: the square footprint reaches one-cell notches, impossible
poses are proven unreachable, and paths end straight along the goal heading."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

from shapec.sim.footprint import PlanStatus
from shapec.sim.lattice_approach import LatticePlanner, axis_heading

# A U opening north (offset off the integer grid, as a seed place is): the notch (10, 11) is
# the docking cell, its approach cell (10, 12) lies between two docked modules.
OFF = np.array([0.3, 0.7])
U = [(9, 10), (10, 10), (11, 10), (9, 11), (11, 11), (9, 12), (11, 12)]
CELLS = [tuple(np.array(c) + OFF) for c in U]
GOAL = (10.3, 12.7, -math.pi / 2)


def _turn_clear(p: np.ndarray, cells: list[tuple[float, float]]) -> bool:
    for cx, cy in cells:
        qx = max(abs(p[0] - cx) - 0.5, 0.0)
        qy = max(abs(p[1] - cy) - 0.5, 0.0)
        if math.hypot(qx, qy) < math.sqrt(0.5):
            return False
    return True


def test_axis_heading() -> None:
    assert axis_heading(0.0) == 0 and axis_heading(math.pi / 2) == 1
    assert axis_heading(-math.pi) == 2 and axis_heading(-math.pi / 2) == 3
    assert axis_heading(0.3) is None


@pytest.mark.parametrize("start", [(3.0, 3.0, 0.0), (20.0, 25.0, 1.0), (10.3, 20.0, 2.0)])
def test_reaches_a_notch_straight_in(start: tuple[float, float, float]) -> None:
    lp = LatticePlanner(30, 30)
    path = lp.plan(start, GOAL, blocked_cells=CELLS)
    assert path is not None and lp.last_status is PlanStatus.EXACT
    assert np.allclose(path[0], start[:2]) and np.allclose(path[-1], GOAL[:2])
    # The last segment runs along the goal heading, from a pre-dock pose where a turn is safe.
    d = path[-1] - path[-2]
    assert abs(math.atan2(d[1], d[0]) - GOAL[2]) < 1e-6
    assert _turn_clear(path[-2], CELLS)
    cells = np.array(CELLS)
    for k, (a, b) in enumerate(itertools.pairwise(path)):
        assert lp.segment_free(a, b, cells, np.zeros((0, 2)), 0.3 if k == 0 else 0.0)
    for p in path[1:-1]:  # every turn happens where the swept disc is clear
        assert _turn_clear(p, CELLS)


def test_a_pose_that_needs_a_turn_in_a_channel_is_unreachable() -> None:
    # A dead-end channel (10, 11)-(11, 11) opening north at (10, 12): facing +x at (10, 11)
    # needs a turn inside the channel.
    ring = [(9, 10), (10, 10), (11, 10), (12, 10), (9, 11), (9, 12), (11, 12), (12, 12), (12, 11)]
    cells = [tuple(np.array(c) + OFF) for c in ring]
    lp = LatticePlanner(30, 30)
    assert lp.plan((3.0, 3.0, 0.0), (10.3, 11.7, 0.0), blocked_cells=cells) is None
    assert lp.last_status is PlanStatus.UNREACHABLE
    # The same cell facing south (straight down the mouth) is fine.
    assert lp.plan((3.0, 3.0, 0.0), (10.3, 11.7, -math.pi / 2), blocked_cells=cells) is not None


def test_goal_on_a_module_is_blocked_and_robots_are_avoided() -> None:
    lp = LatticePlanner(30, 30)
    assert lp.plan((3.0, 3.0, 0.0), (10.3, 10.7, 0.0), blocked_cells=CELLS) is None
    assert lp.last_status is PlanStatus.GOAL_BLOCKED
    robots = np.array([[12.8, 14.6], [7.5, 13.0]])
    path = lp.plan((3.0, 3.0, 0.0), GOAL, blocked_cells=CELLS, robots=robots)
    assert path is not None
    for a, b in itertools.pairwise(path):
        assert lp.segment_free(a, b, np.array(CELLS), robots, 0.3)


def test_same_query_same_path() -> None:
    a = LatticePlanner(30, 30).plan((3.0, 3.0, 0.0), GOAL, blocked_cells=CELLS)
    lp = LatticePlanner(30, 30)
    lp.plan((20.0, 25.0, 1.0), GOAL, blocked_cells=CELLS)
    b = lp.plan((3.0, 3.0, 0.0), GOAL, blocked_cells=CELLS)
    assert a is not None and b is not None and np.array_equal(a, b)


def test_static_obstacles_are_respected() -> None:
    wall = np.array([[5.0, 0.0], [6.0, 0.0], [6.0, 25.0], [5.0, 25.0]])
    lp = LatticePlanner(30, 30, static_obstacles=[wall])
    path = lp.plan((2.0, 5.0, 0.0), GOAL, blocked_cells=CELLS)
    assert path is not None
    assert path[:, 1].max() > 25.5  # round the wall's end


def test_a_cramped_start_drives_straight_out_before_turning() -> None:
    # Between two modules above and below, the square cannot turn: it first drives along its
    # heading (here +x) to where it can.
    cells = [(5.3, 6.7), (5.3, 4.7), *CELLS]
    lp = LatticePlanner(30, 30)
    path = lp.plan((5.3, 5.7, 0.0), GOAL, blocked_cells=cells)
    assert path is not None
    assert abs(path[1, 1] - 5.7) < 1e-9 and abs(path[1, 0] - 5.3) >= 0.5
    assert lp.turn_free(path[1], np.array(cells), np.zeros((0, 2)))


def _ring(cx: int, cy: int, r: int) -> list[tuple[float, float]]:
    """The cells of a square ring of modules with half size r around (cx, cy), offset by OFF."""
    out = []
    for i in range(-r, r + 1):
        for j in range(-r, r + 1):
            if max(abs(i), abs(j)) == r:
                out.append((cx + i + OFF[0], cy + j + OFF[1]))
    return out


def test_an_enclosed_goal_fails_fast_as_unreachable() -> None:
    # The goal inside a closed ring of modules: the search never reaches the window's edge,
    # so it stops there instead of searching up to the whole arena.
    cells = _ring(50, 50, 3)
    goal = (50.3, 50.7, 0.0)
    fast = LatticePlanner(120, 120)
    assert fast.plan((5.0, 5.0, 0.0), goal, blocked_cells=cells) is None
    assert fast.last_status is PlanStatus.UNREACHABLE
    slow = LatticePlanner(120, 120, early_exit=False)
    assert slow.plan((5.0, 5.0, 0.0), goal, blocked_cells=cells) is None
    assert slow.last_status is PlanStatus.UNREACHABLE
    assert fast.last_expansions < slow.last_expansions / 2


def test_an_enclosed_start_fails_fast_as_unreachable() -> None:
    # The start inside a ring of modules, the goal outside in the open: the backward search
    # from the goal would flood the arena; the forward fill from the start proves it enclosed.
    cells = _ring(60, 60, 3)
    goal = (20.3, 20.7, 0.0)
    fast = LatticePlanner(120, 120)
    assert fast.plan((60.3, 60.7, 0.0), goal, blocked_cells=cells) is None
    assert fast.last_status is PlanStatus.UNREACHABLE
    slow = LatticePlanner(120, 120, early_exit=False)
    assert slow.plan((60.3, 60.7, 0.0), goal, blocked_cells=cells) is None
    assert slow.last_status in (PlanStatus.UNREACHABLE, PlanStatus.TIMEOUT)
    assert fast.last_expansions < slow.last_expansions / 2


def _pose(rng: np.random.Generator, cx: int, cy: int) -> tuple[float, float, float]:
    """An axis-aligned pose on a lattice cell within 4 of (cx, cy)."""
    x, y = rng.integers(-4, 5, 2)
    return (cx + int(x) + OFF[0], cy + int(y) + OFF[1], float(rng.integers(0, 4)) * math.pi / 2)


def test_early_exits_give_the_exhaustive_searchs_paths_and_outcomes() -> None:
    # Random small organisms (rings with gaps, scattered modules) and robots: the planner with
    # its early exits returns exactly what searching every window to exhaustion returns.
    rng = np.random.default_rng(11)
    fast = LatticePlanner(40, 40)
    slow = LatticePlanner(40, 40, early_exit=False)
    outcomes: set[PlanStatus] = set()
    for _ in range(60):
        cx, cy = (int(v) for v in rng.integers(12, 28, 2))
        cells = [c for c in _ring(cx, cy, int(rng.integers(2, 5))) if rng.random() < 0.9]
        cells += [(int(x) + OFF[0], int(y) + OFF[1]) for x, y in rng.integers(3, 37, (12, 2))]
        robots = rng.uniform(2, 38, (int(rng.integers(0, 15)), 2))
        start, goal = _pose(rng, cx, cy), _pose(rng, cx, cy)
        if rng.random() < 0.5:
            x, y = rng.uniform(2, 38, 2)
            start = (float(x), float(y), float(rng.uniform(-3, 3)))
        a = slow.plan(start, goal, blocked_cells=cells, robots=robots)
        b = fast.plan(start, goal, blocked_cells=cells, robots=robots)
        assert (a is None) == (b is None)
        if a is not None and b is not None:
            assert np.array_equal(a, b)
        assert fast.last_status is slow.last_status
        outcomes.add(fast.last_status)
    assert {PlanStatus.EXACT, PlanStatus.UNREACHABLE, PlanStatus.GOAL_BLOCKED} <= outcomes
