"""The independent plan validator accepts good plans and rejects every kind of broken one."""

from __future__ import annotations

import numpy as np
import pytest

from shapec.formers.astar.validate import validate_plan
from shapec.maps import GridMap, parse_map

GRID = parse_map("type octile\nheight 3\nwidth 4\nmap\n....\n.@..\n....\n")
STARTS = [(0, 0), (3, 0)]
GOALS = [(1, 0), (2, 0)]


def plan(*frames: list[tuple[int, int]]) -> np.ndarray:
    return np.array(frames, dtype=np.int64)


GOOD = plan([(0, 0), (3, 0)], [(1, 0), (2, 0)])


def test_good_plan_and_waits_pass() -> None:
    assert validate_plan(GRID, STARTS, GOALS, GOOD)
    waits = plan([(0, 0), (3, 0)], [(0, 0), (3, 0)], [(1, 0), (2, 0)], [(1, 0), (2, 0)])
    assert validate_plan(GRID, STARTS, GOALS, waits)
    # Robots are interchangeable: the start rows may list the start cells in any order.
    assert validate_plan(GRID, STARTS[::-1], GOALS, GOOD)


def test_following_is_allowed() -> None:
    starts, goals = [(0, 0), (1, 0)], [(1, 0), (2, 0)]
    assert validate_plan(GRID, starts, goals, plan([(0, 0), (1, 0)], [(1, 0), (2, 0)]))


@pytest.mark.parametrize(
    ("paths", "what", "sequential"),
    [
        (plan([(0, 2), (3, 0)], [(1, 0), (2, 0)]), "not on the start cells", False),
        (plan([(0, 0), (3, 0)], [(2, 0), (2, 0)]), "jumps", False),
        (plan([(0, 0), (3, 0)], [(-1, 0), (3, 0)]), "off the map", False),
        (plan([(0, 0), (3, 0)], [(0, 1), (3, 0)], [(1, 1), (3, 0)]), "on an obstacle", False),
        (plan([(0, 0), (3, 0)], [(1, 0), (2, 0)], [(2, 0), (2, 0)]), "share cell", False),
        (plan([(0, 0), (3, 0)], [(1, 0), (3, 0)]), "final cells differ", False),
        (GOOD, "2 robots move at once", True),
        (np.zeros((2, 3, 2), dtype=np.int64), "shape", False),
    ],
)
def test_broken_plans_are_rejected(paths: np.ndarray, what: str, sequential: bool) -> None:
    verdict = validate_plan(GRID, STARTS, GOALS, paths, sequential=sequential)
    assert not verdict.valid
    assert any(what in e for e in verdict.problems), verdict.problems


def test_swap_is_rejected() -> None:
    g = GridMap.empty(2, 1)
    starts = goals = [(0, 0), (1, 0)]
    swap = plan([(0, 0), (1, 0)], [(1, 0), (0, 0)])
    verdict = validate_plan(g, starts, goals, swap)
    assert not verdict.valid and "swap" in verdict.problems[0]
    rotation_free = plan([(0, 0), (1, 0)], [(0, 0), (1, 0)])
    assert validate_plan(g, starts, goals, rotation_free)
