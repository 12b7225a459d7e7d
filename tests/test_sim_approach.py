"""The OMPL approach planner: statistics, unreachable goals, determinism, independent checks."""

from __future__ import annotations

import itertools
import math
import subprocess
import sys

import numpy as np
import pytest

from shapec.formers.dam.geometry import side_geometry
from shapec.sim.approach import ApproachPlanner, PlanStatus

# The thesis' cross, 7 modules, seed in the middle at (10, 10), lattice heading 0 (north).
CROSS = [(10.0, 10.0), (10.0, 11.0), (10.0, 12.0), (10.0, 9.0), (9.0, 10.0), (11.0, 10.0)]
CROSS.append((12.0, 10.0))


def docking_goals(cells: list[tuple[float, float]]) -> list[np.ndarray]:
    """Approach goals in front of every free side of every module."""
    goals = []
    for c in cells:
        for side in range(4):
            _, _, goal, dock = side_geometry(c[0], c[1], 0, side, 1.0)
            if not any(np.allclose(dock[:2], x) for x in cells):
                goals.append(np.array(goal[:2]))
    return goals


def clearance(p: np.ndarray, cells: np.ndarray, robots: np.ndarray, size: float) -> np.ndarray:
    """Independent exact clearance of points p (k, 2): axis-aligned unit squares, robot discs
    of radius 0.71, the arena walls."""
    qx = np.abs(p[:, None, 0] - cells[None, :, 0]) - 0.5
    qy = np.abs(p[:, None, 1] - cells[None, :, 1]) - 0.5
    box = np.hypot(np.maximum(qx, 0), np.maximum(qy, 0)) + np.minimum(np.maximum(qx, qy), 0)
    c = box.min(axis=1) if len(cells) else np.full(len(p), np.inf)
    if len(robots):
        c = np.minimum(
            c, np.hypot(*(p[:, None, :] - robots[None]).transpose(2, 0, 1)).min(1) - 0.71
        )
    walls = np.minimum(np.minimum(p[:, 0], size - p[:, 0]), np.minimum(p[:, 1], size - p[:, 1]))
    return np.minimum(c, walls)


def assert_path_ok(path: np.ndarray, start, goal, cells, robots, size: float, slack: float) -> None:
    """The planner's contract, checked with this file's own geometry: clearance 0.71 along the
    path, except near start and goal, where it may narrow to what they have (less ``slack``)
    and must widen at half a unit per unit travelled; the goal leaves room for a unit square."""
    start, goal = np.asarray(start[:2], dtype=float), np.asarray(goal[:2], dtype=float)
    assert np.allclose(path[0], start) and np.allclose(path[-1], goal)
    pts = [path[:1]]
    for a, b in itertools.pairwise(path):
        k = max(int(np.ceil(np.hypot(*(b - a)) / 0.005)), 1)
        pts.append(a + (np.arange(1, k + 1)[:, None] / k) * (b - a))
    p = np.concatenate(pts)
    cells = np.asarray(cells, dtype=float).reshape(-1, 2)
    c = clearance(p, cells, robots, size)
    cs, cg = clearance(np.array([start, goal]), cells, robots, size)
    assert cg >= 0.5
    ds, dg = np.hypot(*(p - start).T), np.hypot(*(p - goal).T)
    need = np.minimum(0.71, np.minimum(cs - slack + 0.5 * ds, cg - slack + 0.5 * dg))
    assert np.all(c >= need - 1e-9)
    assert slack < 0.15


def test_statistically_around_a_cross_with_sensed_robots() -> None:
    planner = ApproachPlanner(20, 20, seed=11)
    rng = np.random.default_rng(5)
    goals = docking_goals(CROSS)
    cells = np.array(CROSS)
    solved = 0
    for _ in range(100):
        goal = goals[rng.integers(len(goals))]
        while True:
            start = rng.uniform(1.0, 19.0, 2)
            clear = clearance(start[None], cells, np.zeros((0, 2)), 20)[0]
            if clear > 0.8 and np.hypot(*(start - goal)) > 2.0:
                break
        robots = rng.uniform(1.0, 19.0, (6, 2))
        far = (np.hypot(*(robots - start).T) > 1.2) & (np.hypot(*(robots - goal).T) > 1.6)
        far &= clearance(robots, cells, np.zeros((0, 2)), 20) > 0.8
        robots = robots[far]
        path = planner.plan((*start, 0.0), (*goal, 0.0), blocked_cells=CROSS, robots=robots)
        if path is not None:
            solved += 1
            assert_path_ok(path, start, goal, CROSS, robots, 20.0, planner.end_slack)
            assert planner.check_path(path, blocked_cells=CROSS, robots=robots)
    assert solved >= 97


def test_start_beside_a_robot_and_goal_beside_the_organism() -> None:
    planner = ApproachPlanner(20, 20)
    robots = np.array([[4.0, 5.0]])  # touching the start robot's right side
    start = (3.0, 5.0, 0.0)
    goal = (12.0, 9.0, 0.0)  # below the east arm's tip: 0.5 from (12, 10), 0.71 from (11, 10)
    path = planner.plan(start, goal, blocked_cells=CROSS, robots=robots)
    assert path is not None, planner.last_status
    assert planner.last_status is PlanStatus.EXACT
    assert_path_ok(path, start, goal, CROSS, robots, 20.0, planner.end_slack)


def test_goal_in_an_enclosed_cavity_is_unreachable() -> None:
    ring = [(x, y) for x in range(5, 10) for y in range(5, 10) if x in (5, 9) or y in (5, 9)]
    planner = ApproachPlanner(20, 20)
    path = planner.plan(
        (2.0, 2.0, 0.0), (7.0, 7.0, 0.0), blocked_cells=[(float(x), float(y)) for x, y in ring]
    )
    assert path is None
    assert planner.last_status is PlanStatus.UNREACHABLE


def test_goal_on_an_obstacle_or_start_inside_one() -> None:
    block = np.array([[8.0, 8.0], [12.0, 8.0], [12.0, 12.0], [8.0, 12.0]])
    planner = ApproachPlanner(20, 20, static_obstacles=[block])
    assert planner.plan((2.0, 2.0, 0.0), (10.0, 10.0, 0.0)) is None
    assert planner.last_status is PlanStatus.GOAL_BLOCKED
    assert planner.plan((10.0, 10.0, 0.0), (2.0, 2.0, 0.0)) is None
    assert planner.last_status is PlanStatus.START_BLOCKED
    assert planner.plan((2.0, 2.0, 0.0), (10.0, 5.0, 0.0), robots=np.array([[10.5, 5.5]])) is None
    assert planner.last_status is PlanStatus.GOAL_BLOCKED


def test_path_around_a_static_wall_and_independent_recheck() -> None:
    wall = np.array([[9.0, 0.0], [10.0, 0.0], [10.0, 15.0], [9.0, 15.0]])
    planner = ApproachPlanner(20, 20, static_obstacles=[wall])
    start, goal = (3.0, 3.0, 0.0), (16.0, 3.0, 0.0)
    path = planner.plan(start, goal)
    assert path is not None
    assert path[:, 1].max() > 15.0 + 0.7  # it went round the top of the wall
    assert planner.check_path(path)
    assert not planner.check_path(np.array([start[:2], goal[:2]]))


def test_deterministic_within_one_process_and_across_instances() -> None:
    robots = np.array([[6.0, 14.0], [14.0, 6.0], [5.0, 8.0]])
    query = ((2.0, 17.0, 0.0), (14.0, 10.0, 0.0))
    a = ApproachPlanner(20, 20, seed=3)
    first = a.plan(*query, blocked_cells=CROSS, robots=robots)
    a.plan((2.0, 2.0, 0.0), (18.0, 18.0, 0.0), blocked_cells=CROSS)  # other work in between
    again = a.plan(*query, blocked_cells=CROSS, robots=robots)
    other = ApproachPlanner(20, 20, seed=3).plan(*query, blocked_cells=CROSS, robots=robots)
    assert first is not None and again is not None and other is not None
    assert np.array_equal(first, again)
    assert np.array_equal(first, other)
    paths = [
        ApproachPlanner(20, 20, seed=s).plan(*query, blocked_cells=CROSS, robots=robots)
        for s in range(4)
    ]
    assert any(not np.array_equal(paths[0], p) for p in paths[1:])


@pytest.mark.parametrize("yaw", [math.pi, -math.pi, 3 * math.pi])
def test_any_yaw_is_accepted(yaw: float) -> None:
    planner = ApproachPlanner(10, 10)
    path = planner.plan((2.0, 2.0, yaw), (8.0, 8.0, yaw))
    assert path is not None
    assert len(path) == 2  # open space: the shortcut is the straight line


def test_first_query_in_a_fresh_process_and_a_quiet_exit() -> None:
    """The first query pays no import inside its time limit, and OMPL leaves no leaked
    instances (nanobind reports them on stderr at exit)."""
    code = (
        "from shapec.sim.approach import ApproachPlanner\n"
        "p = ApproachPlanner(20, 20)\n"
        "path = p.plan((2, 2, 0), (18, 18, 0), blocked_cells=[(10, 10)], time_limit=0.01)\n"
        "print(p.last_status.value, len(path))\n"
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert done.returncode == 0, done.stderr
    assert done.stdout.split()[0] == "exact"
    assert "leak" not in done.stderr.lower()


def test_non_finite_input_is_refused() -> None:
    with pytest.raises(ValueError):
        ApproachPlanner(10, 10).plan((math.nan, 1.0, 0.0), (5.0, 5.0, 0.0))


def test_large_arena_plans_in_windows() -> None:
    """A 300 x 300 arena keeps no whole-arena grid; queries still plan around obstacles."""
    wall = np.array([[150.0, 90.0], [151.0, 90.0], [151.0, 110.0], [150.0, 110.0]])
    planner = ApproachPlanner(300, 300, static_obstacles=[wall])
    assert planner.base is None
    start, goal = (145.0, 100.0, 0.0), (156.0, 100.0, 0.0)
    path = planner.plan(start, goal, blocked_cells=[(160.0, 100.0)])
    assert path is not None, planner.last_status
    assert path[:, 1].max() > 110.7 or path[:, 1].min() < 89.3
    assert planner.check_path(path, blocked_cells=[(160.0, 100.0)])
