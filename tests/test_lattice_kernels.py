"""The compiled lattice query (``shapec.sim.lattice_kernels``) returns what the planner's Python
returns, field for field and bit for bit: path, pre-dock point, status, expansions, leak."""

from __future__ import annotations

import math

import numpy as np
import pytest

from shapec.sim.footprint import ApproachPlan, PlanStatus
from shapec.sim.lattice_approach import LatticePlanner

OFF = np.array([0.3, 0.7])


def _ring(cx: int, cy: int, r: int) -> list[tuple[float, float]]:
    return [
        (cx + i + OFF[0], cy + j + OFF[1])
        for i in range(-r, r + 1)
        for j in range(-r, r + 1)
        if max(abs(i), abs(j)) == r
    ]


def _same(a: ApproachPlan, b: ApproachPlan) -> bool:
    paths = (a.path is None and b.path is None) or (
        a.path is not None
        and b.path is not None
        and a.path.shape == b.path.shape
        and bool(np.all(a.path == b.path))
    )
    return (
        paths
        and a.status is b.status
        and a.predock == b.predock
        and a.effort == b.effort
        and a.leaked == b.leaked
    )


def _instances(seed: int, n: int, side: int):
    """Random organisms (rings with gaps, scattered modules), robots, and starts on the
    lattice, off it at any heading, or pressed against modules (too cramped to turn)."""
    rng = np.random.default_rng(seed)
    for _ in range(n):
        cx, cy = (int(v) for v in rng.integers(10, side - 10, 2))
        cells = [c for c in _ring(cx, cy, int(rng.integers(1, 5))) if rng.random() < 0.85]
        cells += [(int(x) + OFF[0], int(y) + OFF[1])
                  for x, y in rng.integers(3, side - 3, (int(rng.integers(0, 25)), 2))]  # fmt: skip
        robots = rng.uniform(2, side - 2, (int(rng.integers(0, 12)), 2))
        robots = np.vstack([robots, rng.normal((cx, cy), 2.0, (int(rng.integers(0, 4)), 2))])
        gx, gy = rng.integers(-4, 5, 2)
        heading = float(rng.integers(0, 4)) * math.pi / 2 - (math.pi if rng.random() < 0.2 else 0)
        goal = (cx + int(gx) + OFF[0], cy + int(gy) + OFF[1], heading)
        kind = rng.random()
        if kind < 0.4:
            sx, sy = rng.integers(-5, 6, 2)
            start = (cx + int(sx) + OFF[0] + 0.5 * int(rng.integers(0, 2)), cy + int(sy) + OFF[1],
                     float(rng.integers(-2, 3)) * math.pi / 2)  # fmt: skip
        elif kind < 0.7 or not cells:
            x, y = rng.uniform(1, side - 1, 2)
            start = (float(x), float(y), float(rng.uniform(-4, 4)))
        else:  # beside a module: cannot turn where it stands
            c = cells[int(rng.integers(len(cells)))]
            start = (c[0] + float(rng.choice([-1.02, 1.02])), c[1] + float(rng.uniform(-0.3, 0.3)),
                     float(rng.uniform(-4, 4)))  # fmt: skip
        yield start, goal, cells, robots


@pytest.mark.parametrize("early_exit", [True, False])
def test_the_compiled_query_is_the_python_query(early_exit: bool) -> None:
    fast = LatticePlanner(36, 36, early_exit=early_exit)
    ref = LatticePlanner(36, 36, early_exit=early_exit, compiled=False)
    assert fast.compiled and not ref.compiled
    seen: set[PlanStatus] = set()
    moved = 0
    for start, goal, cells, robots in _instances(5 if early_exit else 6, 150, 36):
        a = fast.solve(start, goal, blocked_cells=cells, robots=robots)
        b = ref.solve(start, goal, blocked_cells=cells, robots=robots)
        assert _same(a, b), (start, goal)
        seen.add(a.status)
        moved += (
            a.path is not None
            and len(a.path) > 1
            and not ref.turn_free(
                np.array(start[:2]), np.asarray(cells), ref.drop_touching(robots, start[:2])
            )
        )
    assert {PlanStatus.EXACT, PlanStatus.UNREACHABLE, PlanStatus.GOAL_BLOCKED} <= seen
    assert moved > 0  # cramped starts that drove out first were among them


def test_the_compiled_query_times_out_as_the_python_does() -> None:
    fast = LatticePlanner(60, 60, max_expansions=300)
    ref = LatticePlanner(60, 60, max_expansions=300, compiled=False)
    start, goal = (5.3, 5.7, 0.0), (50.3, 50.7, 0.0)
    a, b = fast.solve(start, goal), ref.solve(start, goal)
    assert a.status is PlanStatus.TIMEOUT and _same(a, b)


def test_off_lattice_cells_are_refused_by_both() -> None:
    for planner in (LatticePlanner(30, 30), LatticePlanner(30, 30, compiled=False)):
        with pytest.raises(ValueError, match="lattice"):
            planner.solve((5.0, 5.0, 0.0), (10.0, 10.0, 0.0), blocked_cells=[(12.25, 12.0)])


def test_static_polygons_keep_the_python_search() -> None:
    box = np.array([[10.0, 10.0], [12.0, 10.0], [12.0, 12.0], [10.0, 12.0]])
    assert not LatticePlanner(30, 30, static_obstacles=[box]).compiled
