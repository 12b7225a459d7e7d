"""Both A* planners on hand-sized instances with known optimal cost, and property tests."""

from __future__ import annotations

import time

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from shapec.compiler.goal import goal_cluster
from shapec.compiler.ir import build
from shapec.dsl.tree import TreeNode
from shapec.formers.astar import heuristics, joint, scalable
from shapec.formers.astar.measures import path_stats
from shapec.formers.astar.problem import (
    GridProblem,
    Status,
    cost_matrix,
    diagnose,
    goal_distances,
    line_starts,
    lower_bounds,
    place_goal,
)
from shapec.formers.astar.validate import validate_plan
from shapec.maps import GridMap, parse_map


def problem(grid: GridMap, starts: list, goals: list) -> GridProblem:
    return GridProblem(grid, tuple(starts), tuple(goals))


def check(p: GridProblem, r) -> dict:
    assert r.status.solved, r.message
    assert validate_plan(p.grid, p.starts, p.goals, r.paths, sequential=r.sequential).valid
    return path_stats(r.paths, sequential=r.sequential)


# A corridor that forces a detour: the straight way from (0, 0) to (0, 2) is blocked.
DETOUR = parse_map("type octile\nheight 3\nwidth 4\nmap\n....\n@@@.\n....\n")


@pytest.mark.parametrize(
    ("grid", "starts", "goals", "moves"),
    [
        (GridMap.empty(5, 5), [(0, 0)], [(3, 0)], 3),
        (GridMap.empty(5, 1), [(0, 0), (1, 0)], [(2, 0), (3, 0)], 4),
        (DETOUR, [(0, 0)], [(0, 2)], 8),
        (DETOUR, [(0, 0), (1, 0)], [(0, 2), (1, 2)], 14),
        (GridMap.empty(3, 1), [(0, 0), (2, 0)], [(0, 0), (2, 0)], 0),
        # A line of three turned into a column through its middle: the ends move two each.
        (GridMap.empty(5, 5), [(1, 2), (2, 2), (3, 2)], [(2, 1), (2, 2), (2, 3)], 4),
    ],
)
def test_known_optimal_costs(grid: GridMap, starts: list, goals: list, moves: int) -> None:
    p = problem(grid, starts, goals)
    for name in ("assignment", "dijkstra", "manhattan", "euclid"):
        r = joint.plan(p, heuristic=name, weight=1, deadline=time.perf_counter() + 10)
        s = check(p, r)
        assert r.status is Status.EXACT
        assert s["moves"] == moves and s["cost"] == pytest.approx(0.2 * moves)
        # The thesis' weight (5 on h, its cost units): a valid plan, optimality not proven.
        thesis = joint.plan(p, heuristic=name, deadline=time.perf_counter() + 10)
        check(p, thesis)
        assert thesis.status is (Status.EXACT if name in ("assignment", "dijkstra") else
                                 Status.SOLVED)  # fmt: skip
    r = scalable.plan(p)
    s = check(p, r)
    assert (
        s["moves"] >= moves
        and s["makespan"] >= lower_bounds(cost_matrix(p, goal_distances(p))).makespan
    )


def test_every_heuristic_solves_a_small_reconfiguration() -> None:
    p = problem(GridMap.empty(6, 6), [(1, 1), (2, 1), (3, 1)], [(2, 2), (2, 3), (3, 3)])
    best = None
    for name in heuristics.NAMES:
        r = joint.plan(p, heuristic=name, weight=1, deadline=time.perf_counter() + 10)
        s = check(p, r)
        expected = Status.EXACT if name in heuristics.ADMISSIBLE else Status.SOLVED
        assert r.status is expected
        if name == "dijkstra":
            best = s["moves"]
    assert best == lower_bounds(cost_matrix(p, goal_distances(p))).soc


def tshape(n: int):
    """A T: a bar of three with the seed in the middle, the stem growing down to n modules."""
    stem: TreeNode = TreeNode()
    for _ in range(n - 4):
        stem = TreeNode((("M", stem),))
    return build("t", TreeNode((("L", TreeNode()), ("R", TreeNode()), ("B", stem))))


def test_ten_module_tshape_is_optimal_with_few_expansions() -> None:
    """The thesis needed 20,533 expansions here; the assignment heuristic walks the plan."""
    grid = GridMap.empty(16, 16)
    at = grid.centre()
    goals = place_goal(goal_cluster(tshape(10)), at)
    p = problem(grid, line_starts("horizontal", 10, grid, at), goals)
    r = joint.plan(p, heuristic="assignment", deadline=time.perf_counter() + 30)
    s = check(p, r)
    assert r.status is Status.EXACT
    assert s["moves"] == lower_bounds(cost_matrix(p, goal_distances(p))).soc
    assert r.expansions <= 1000


def test_joint_timeout_reports_statistics() -> None:
    grid = GridMap.empty(16, 16)
    at = grid.centre()
    goals = place_goal(goal_cluster(tshape(10)), at)
    p = problem(grid, line_starts("vertical", 10, grid, (3, 8)), goals)
    r = joint.plan(p, heuristic="dijkstra", deadline=time.perf_counter() + 0.2)
    assert r.status is Status.TIMEOUT and r.paths is None
    assert r.expansions > 0 and "search/open_size" in r.series
    assert r.trace(p).paths.shape == (1, 10, 2)


def test_infeasible_inputs_are_diagnosed_not_searched() -> None:
    g = parse_map("type octile\nheight 3\nwidth 3\nmap\n.@.\n.@.\n.@.\n")
    cases = [
        (problem(g, [(0, 0)], [(2, 0)]), Status.INFEASIBLE, "unreachable"),
        (problem(g, [(1, 0)], [(0, 0)]), Status.INVALID_START, "obstacle"),
        (problem(g, [(0, 0)], [(5, 0)]), Status.INFEASIBLE, "off the"),
        (problem(g, [(0, 0)], [(0, 1), (0, 2)]), Status.INFEASIBLE, "too few robots"),
        (problem(g, [(0, 0), (0, 0)], [(0, 1), (0, 2)]), Status.INVALID_START, "coincide"),
    ]
    for p, status, what in cases:
        for planner in (joint.plan, scalable.plan):
            r = planner(p)
            assert r.status is status and what in r.message and r.paths is None


def test_scalable_dense_block_meets_its_bounds() -> None:
    """40 random robots into a dense 8-wide block on a 14 x 14 map: valid, near the bounds."""
    rng = np.random.default_rng(7)
    grid = GridMap.empty(14, 14)
    goals = [(3 + k % 8, 5 + k // 8) for k in range(40)]
    ys, xs = np.nonzero(~grid.blocked)
    pick = rng.choice(xs.size, 40, replace=False)
    p = problem(grid, [(int(xs[k]), int(ys[k])) for k in pick], goals)
    r = scalable.plan(p)
    s = check(p, r)
    b = lower_bounds(cost_matrix(p, goal_distances(p)))
    assert b.makespan <= s["makespan"] <= b.makespan + 2
    assert b.soc <= s["sum_of_costs"] <= 1.05 * b.soc
    plain = scalable.plan(p, refine=False)  # the TSWAP plan alone is valid too
    check(p, plain)


def test_scalable_is_deterministic() -> None:
    grid = GridMap.empty(10, 10)
    p = problem(grid, [(0, k) for k in range(10)], [(5, k) for k in range(10)])
    a, b = scalable.plan(p), scalable.plan(p)
    assert np.array_equal(a.paths, b.paths)


def test_narrow_corridor_forces_queueing() -> None:
    """Four robots through a one-cell-wide corridor into a dead end: a queue, no swaps."""
    g = parse_map("type octile\nheight 3\nwidth 7\nmap\n.......\n@@@@@@.\n@@@@@@.\n")
    p = problem(g, [(0, 0), (1, 0), (2, 0), (3, 0)], [(6, 2), (6, 1), (6, 0), (5, 0)])
    for r in (scalable.plan(p), scalable.plan(p, refine=False), joint.plan(p)):
        check(p, r)


@st.composite
def instances(draw: st.DrawFn) -> GridProblem:
    w = draw(st.integers(2, 5))
    h = draw(st.integers(1, 4))
    blocked = np.array(draw(st.lists(st.booleans(), min_size=w * h, max_size=w * h)))
    blocked = blocked.reshape(h, w) & (np.arange(w * h).reshape(h, w) % 3 == 0)
    grid = GridMap(blocked)
    free = [(x, y) for y in range(h) for x in range(w) if not blocked[y, x]]
    n = draw(st.integers(1, min(3, len(free))))
    starts = draw(st.permutations(free))[:n]
    goals = draw(st.permutations(free))[:n]
    return problem(grid, list(starts), list(goals))


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(instances())
def test_any_plan_returned_is_valid(p: GridProblem) -> None:
    reason = diagnose(p)
    for r in (
        joint.plan(p, deadline=time.perf_counter() + 2),
        scalable.plan(p, deadline=time.perf_counter() + 5),
    ):
        if reason is not None:
            assert r.status is reason[0] and r.paths is None
            continue
        if r.paths is not None:
            assert validate_plan(p.grid, p.starts, p.goals, r.paths, sequential=r.sequential).valid
        if r.planner == "joint":
            # Unlabelled robots moving one at a time can always reach a reachable goal set.
            assert r.status is Status.EXACT
            assert (
                path_stats(r.paths, sequential=True)["moves"]
                == lower_bounds(cost_matrix(p, goal_distances(p))).soc
            )


def test_two_components_keep_their_own_robots() -> None:
    """Regression: a robot must never be assigned a goal in another part of the map."""
    g = parse_map("type octile\nheight 1\nwidth 7\nmap\n..@....\n")
    p = problem(g, [(0, 0), (3, 0), (6, 0), (4, 0), (5, 0)],
                [(4, 0), (0, 0), (3, 0), (6, 0), (5, 0)])  # fmt: skip
    for r in (scalable.plan(p), scalable.plan(p, refine=False), joint.plan(p)):
        s = check(p, r)
        assert s["moves"] == 0


@st.composite
def crowded(draw: st.DrawFn) -> GridProblem:
    w = draw(st.integers(2, 7))
    h = draw(st.integers(1, 6))
    blocked = np.array(draw(st.lists(st.booleans(), min_size=w * h, max_size=w * h)))
    blocked = blocked.reshape(h, w) & (np.arange(w * h).reshape(h, w) % 2 == 0)
    grid = GridMap(blocked)
    free = [(x, y) for y in range(h) for x in range(w) if not blocked[y, x]]
    n = draw(st.integers(1, min(10, len(free))))
    return problem(grid, draw(st.permutations(free))[:n], draw(st.permutations(free))[:n])


@settings(max_examples=80, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(crowded())
def test_scalable_is_complete_and_valid_on_crowded_maps(p: GridProblem) -> None:
    reason = diagnose(p)
    for refine in (False, True):
        r = scalable.plan(p, refine=refine, deadline=time.perf_counter() + 10)
        if reason is not None:
            assert r.status is reason[0]
            continue
        assert r.status is Status.SOLVED, r.message
        assert validate_plan(p.grid, p.starts, p.goals, r.paths).valid


def test_a_default_arena_too_large_to_allocate_is_a_clear_error() -> None:
    from shapec.errors import InfeasibleError
    from shapec.formers.astar.problem import MAX_ARENA_SIDE, default_arena

    assert default_arena(10, MAX_ARENA_SIDE - 6, False).width == MAX_ARENA_SIDE
    with pytest.raises(InfeasibleError, match="give a smaller shape or a --map"):
        default_arena(100_000, 2 * 100_000 + 1, True)


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(crowded())
def test_flow_makespan_is_the_least_feasible_horizon(p: GridProblem) -> None:
    """The plan's makespan T is optimal: the time-expanded network of T - 1 has no flow."""
    from shapec.formers.astar.flow import FlowPlanner

    if diagnose(p) is not None:
        return
    r = scalable.plan(p, deadline=time.perf_counter() + 10)
    s = check(p, r)
    tswap = check(p, scalable.plan(p, refine=False))
    assert s["makespan"] <= tswap["makespan"]
    fp = FlowPlanner(p)
    assert s["makespan"] == 0 or not fp.network(s["makespan"] - 1).feasible()


def test_progress_reports_expansions_open_size_and_best_f(monkeypatch) -> None:
    from shapec.formers.astar import lacam

    monkeypatch.setattr(joint, "PROGRESS_EVERY_S", 0.0)  # report at every expansion
    p = problem(GridMap.empty(6, 6), [(1, 1), (2, 1), (3, 1)], [(2, 2), (2, 3), (3, 3)])
    seen: list[dict] = []
    r = joint.plan(p, heuristic="euclid", progress=seen.append)
    check(p, r)
    assert seen and {"expansions", "open", "best_f", "elapsed_s"} <= set(seen[-1])
    assert [s["expansions"] for s in seen] == sorted(s["expansions"] for s in seen)
    assert seen[-1]["expansions"] <= r.expansions
    phases: list[dict] = []
    scalable.plan(p, progress=phases.append)
    assert phases and all("phase" in s for s in phases)
    monkeypatch.setattr(lacam, "PROGRESS_EVERY_S", -1.0)
    lab = GridProblem(p.grid, p.starts, p.goals, labelled=True)
    steps: list[dict] = []
    assert lacam.plan(lab, progress=steps.append).status is Status.SOLVED
    assert steps and "at_goal" in steps[0]


def test_the_bottleneck_reports_progress_and_stops_at_its_deadline(monkeypatch) -> None:
    from shapec.formers.astar import problem as prob

    cost = np.random.default_rng(3).integers(0, 200, size=(60, 60))
    reports: list[dict] = []
    monkeypatch.setattr(prob, "BOTTLENECK_PROGRESS_S", -1.0)
    assert prob.bottleneck(cost, None, reports.append) == prob.bottleneck(cost)
    assert reports and all(r["phase"] == "bottleneck" and "B in [" in r["message"]
                           for r in reports)  # fmt: skip
    with pytest.raises(prob.PlanningStopped) as stop:
        prob.bottleneck_assignment(cost, time.perf_counter() - 1.0)
    assert stop.value.status is Status.TIMEOUT and "bottleneck assignment" in stop.value.message


def test_joint_reports_progress_inside_one_expansion(monkeypatch) -> None:
    p = GridProblem(GridMap.empty(8, 8), tuple((x, 0) for x in range(6)),
                    tuple((x, 7) for x in range(6)))  # fmt: skip
    reports: list[dict] = []
    monkeypatch.setattr(joint, "PROGRESS_EVERY_S", -1.0)
    joint.plan(p, heuristic="assignment", max_expansions=2, progress=reports.append)
    inside = [r for r in reports if "expanding a state" in r.get("message", "")]
    assert len(inside) == 6 and inside[-1]["message"].startswith("expanding a state: 5 of 6")
