"""Turn-aware schedules: square robots turn only where the cells around them are free."""

from __future__ import annotations

import numpy as np
import pytest

from shapec.formers.astar.execute import ExecConfig, execute_plan
from shapec.formers.astar.turns import (
    check_schedule,
    naive_schedule,
    start_axes,
    turn_aware_schedule,
)
from shapec.maps import GridMap


def _problem(seed: int, n: int = 6) -> tuple[GridMap, list, list, np.ndarray]:
    """A formation on a 14 x 14 map with a few obstacles: a connected blob of goal cells in
    the middle, robots scattered with a free cell between any two, headings at random."""
    rng = np.random.default_rng(seed)
    grid = GridMap.empty(14, 14)
    goals = [(7, 7)]
    while len(goals) < n:
        x, y = goals[int(rng.integers(len(goals)))]
        dx, dy = ((1, 0), (-1, 0), (0, 1), (0, -1))[int(rng.integers(4))]
        if (x + dx, y + dy) not in goals:
            goals.append((x + dx, y + dy))
    for _ in range(4):
        x, y = (int(v) for v in rng.integers(0, 14, size=2))
        if max(abs(x - 7), abs(y - 7)) > 4:
            grid.blocked[y, x] = True
    starts: list = []
    while len(starts) < n:
        c = (int(rng.integers(1, 13)), int(rng.integers(1, 13)))
        around = [(c[0] + dx, c[1] + dy) for dx in (-1, 0, 1) for dy in (-1, 0, 1)]
        if c not in goals and all(grid.free(a) and a not in starts for a in around):
            starts.append(c)
    goals = [goals[int(k)] for k in rng.permutation(n)]
    return grid, starts, goals, rng.integers(-1, 2, size=n)


def _independent_violations(schedule, grid: GridMap) -> list[str]:
    """The turn rules, written again without the module's helpers."""
    cells, axes = schedule.cells, schedule.axes
    out = []
    for t in range(cells.shape[0] - 1):
        for i in range(cells.shape[1]):
            a, b = tuple(cells[t, i]), tuple(cells[t + 1, i])
            if a != b:
                axis = 0 if a[1] == b[1] else 1
                if abs(a[0] - b[0]) + abs(a[1] - b[1]) != 1 or axes[t, i] != axis:
                    out.append(f"robot {i} moves badly at step {t}")
                if not grid.free(b):
                    out.append(f"robot {i} enters an obstacle at step {t}")
            elif axes[t, i] != axes[t + 1, i] or axes[t, i] == -1:
                around = {(a[0] + dx, a[1] + dy) for dx in (-1, 0, 1) for dy in (-1, 0, 1)}
                around.discard(a)
                if any(not grid.free(c) for c in around):
                    out.append(f"robot {i} turns at step {t} beside an obstacle")
                for j in range(cells.shape[1]):
                    if j != i and ({tuple(cells[t, j]), tuple(cells[t + 1, j])} & around):
                        out.append(f"robot {i} turns at step {t} beside robot {j}")
        if len({tuple(c) for c in cells[t + 1]}) < cells.shape[1]:
            out.append(f"two robots share a cell at step {t + 1}")
    return out


@pytest.mark.parametrize("seed", range(12))
def test_a_turn_aware_schedule_never_turns_beside_an_occupied_cell(seed: int) -> None:
    grid, starts, goals, axes = _problem(seed)
    schedule = turn_aware_schedule(grid, starts, goals, axes)
    assert schedule is not None and schedule.turn_aware
    assert check_schedule(grid, schedule, goals) == []
    assert _independent_violations(schedule, grid) == []
    assert [tuple(c) for c in schedule.cells[0]] == starts
    assert [tuple(c) for c in schedule.cells[-1]] == goals
    assert (schedule.axes[-1] >= 0).all()  # everybody ends on a lattice axis
    # A turn costs a step, and a robot off the lattice must turn before it moves.
    dist = [abs(s[0] - g[0]) + abs(s[1] - g[1]) for s, g in zip(starts, goals, strict=True)]
    assert schedule.makespan >= max(d + int(a == -1) for d, a in zip(dist, axes, strict=True))


# Robot 1 parks in (2, 1) first; robot 0 then drives (0, 2) -> (2, 2) and on up to (2, 0)?
# No: it turns the corner (2, 2) -> (2, 3), right beside the parked robot.
CORNER = np.array([
    [[0, 2], [2, 0]],
    [[1, 2], [2, 1]],
    [[2, 2], [2, 1]],
    [[2, 3], [2, 1]],
])  # fmt: skip


def test_check_schedule_flags_a_turn_beside_a_parked_robot() -> None:
    grid = GridMap.empty(5, 5)
    naive = naive_schedule(CORNER, np.array([0, 1]))
    problems = check_schedule(grid, naive, [(2, 3), (2, 1)])
    assert any("robot 0 turns in (2, 2) beside occupied" in p for p in problems)


def test_the_corner_plan_executes_turn_aware_and_forms() -> None:
    result = execute_plan(CORNER, 5, 5, config=ExecConfig(timeout=60.0))
    assert result.schedule is not None and result.schedule.turn_aware
    assert result.status == "formed"
    assert sorted(result.final_cells) == [(2, 1), (2, 3)]
    # The turn cost steps (the schedule waits or goes round), and nobody was knocked askew.
    assert result.schedule.makespan > CORNER.shape[0] - 1
    assert result.max_overlap < 0.05
    stats = result.stats()
    assert stats["schedule"] == "turn-aware" and stats["plan_steps"] == 3


def test_start_axes_snap_only_near_the_lattice() -> None:
    deg = np.radians([0.0, 4.0, 90.0, -178.0, 45.0, 12.0])
    assert start_axes(deg).tolist() == [0, 0, 1, 0, -1, -1]


def test_a_line_through_the_goal_cells_gets_a_schedule_by_reassigning() -> None:
    # Seven robots in a column through a plus of goal cells, each assigned the next goal in
    # the list (the robots on goal cells would have to swap around).
    grid = GridMap.empty(9, 11)
    starts = [(4, y) for y in range(2, 9)]
    goals = [(4, 4), (4, 5), (4, 6), (3, 5), (5, 5), (6, 5), (4, 7)][::-1]
    axes = np.ones(7, dtype=np.int64)
    schedule = turn_aware_schedule(grid, starts, goals, axes, reassign=True)
    assert schedule is not None
    assert check_schedule(grid, schedule, goals) == []
    ends = [tuple(c) for c in schedule.cells[-1]]
    assert sorted(ends) == sorted(goals)
    # Robots that start on goal cells stay there.
    assert all(ends[i] == s for i, s in enumerate(starts) if s in goals)


def _walled_line() -> tuple[GridMap, list, list]:
    """Nine robots in a packed row; the two at (4, 6) and (8, 6) stand on their own goals, so
    whichever of them is planned, the three robots between them can neither drive out of the
    row nor turn in it. Their goals are a column off the row."""
    grid = GridMap.empty(13, 13)
    starts = [(x, 6) for x in range(2, 11)]
    column = [(6, y) for y in (7, 8, 9, 10, 2, 3, 4)]
    goals = [column.pop(0) if s not in ((4, 6), (8, 6)) else s for s in starts]
    return grid, starts, goals


def test_a_walled_in_line_is_staged_through_open_cells() -> None:
    grid, starts, goals = _walled_line()
    schedule = turn_aware_schedule(grid, starts, goals, np.zeros(9, dtype=np.int64))
    assert schedule is not None and schedule.turn_aware
    assert check_schedule(grid, schedule, goals) == []
    assert _independent_violations(schedule, grid) == []
    assert [tuple(c) for c in schedule.cells[-1]] == goals  # labelled goals are kept
    # The robots on their goals leave them for a while: the row unwinds first.
    on_goal = [i for i, (s, g) in enumerate(zip(starts, goals, strict=True)) if s == g]
    left = [any(tuple(schedule.cells[t, i]) != starts[i] for t in range(schedule.makespan))
            for i in on_goal]  # fmt: skip
    assert all(left)
    # Somewhere mid-schedule no robot stands in the row any more.
    rows = schedule.cells[:, :, 1]
    assert any((rows[t] != 6).all() for t in range(schedule.makespan))

