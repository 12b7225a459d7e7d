"""LaCAM*'s compiled search space (``space.Space``): growth, hashing, priority orders."""

from __future__ import annotations

import time

import numpy as np

from shapec.formers.astar import lacam, pibt, space
from shapec.formers.astar.problem import GridProblem, Status
from shapec.formers.astar.validate import validate_plan
from shapec.maps import GridMap


def _problem(side: int, n: int, seed: int) -> GridProblem:
    rng = np.random.default_rng(seed)
    cells = [(x, y) for y in range(side) for x in range(side)]
    pick = rng.permutation(len(cells))
    starts = tuple(cells[k] for k in pick[:n])
    goals = tuple(cells[k] for k in pick[n : 2 * n])
    return GridProblem(GridMap.empty(side, side), starts, goals, labelled=True)


def _search(p: GridProblem, visits: int, seed: int) -> tuple[space.Space, pibt.Generator]:
    """``visits`` node visits of LaCAM's search, growing the arrays as asked."""
    started = pibt.start(p, "lacam", 0.0, None, np.random.default_rng(seed))
    assert not isinstance(started, lacam.PlanResult)
    gen, dist = started
    s = space.Space(p.n, dist.shape[1], 10**6, seed)
    q0 = np.array([p.index(c) for c in p.starts], dtype=np.int32)
    order = pibt.order_of(pibt.initial_priorities(gen, q0))
    s.add_root(q0, order, gen.goal, dist, gen.arrays())
    while int(s.st[space.VISITS]) < visits:
        why = s.visit(64, order, gen.goal, dist, gen.arrays())
        if why == space.GROW:
            s.grow()
        elif why == space.FOUND:
            s.st[space.BOUND] = space.INF  # keep searching past the goal (as LaCAM* does)
        elif why != space.BUDGET:
            break
    return s, gen


def test_the_space_grows_and_keeps_every_configuration_once() -> None:
    p = _problem(8, 12, 0)
    s, _ = _search(p, 3000, 0)
    k = s.nodes
    assert k > 1024  # past the first allocation: grown, the hash table rebuilt
    q = s.q[:k]
    assert len({row.tobytes() for row in q}) == k  # no configuration stored twice
    hashes = np.array([space.config_hash(row) for row in q], dtype=np.uint64)
    assert np.array_equal(hashes, s.hv[:k])


def test_a_child_order_is_the_order_of_its_priorities() -> None:
    # The order derived from the parent's equals sorting PIBT's priorities along the chain
    # (the first visits of a depth-first search: each node the child of the one before),
    # priorities in exact arithmetic: steps off the goal since the last arrival, then the
    # start fraction (floats round frac + k - k, and ties of equal fractions then flip).
    p = _problem(10, 30, 1)
    s, gen = _search(p, 25, 1)
    frac = pibt.initial_priorities(gen, s.config(0))
    order = pibt.order_of(frac)
    steps = np.zeros(p.n, dtype=np.int64)
    checked = 0
    for k in range(1, s.nodes):
        if int(s.parent[k]) != k - 1:
            break
        off = s.config(k) != gen.goal
        steps = np.where(off, steps + 1, 0)
        want = np.lexsort((np.arange(p.n), -frac, -steps))
        assert np.array_equal(s.order_of(k, order, gen.goal), want), k
        checked += 1
    assert checked >= 10


def test_lacam_alone_is_deterministic_and_valid() -> None:
    p = _problem(10, 20, 2)
    runs = [lacam.plan(p, deadline=time.perf_counter() + 5, rng=np.random.default_rng(9),
                       anytime=False, reverse=False) for _ in range(2)]  # fmt: skip
    a, b = runs
    assert a.status is Status.SOLVED and np.array_equal(a.paths, b.paths)
    assert a.generated == b.generated and a.expansions == b.expansions
    assert validate_plan(p.grid, p.starts, p.goals, a.paths, labelled=True).valid


def test_lacam_star_without_the_lns_stops_by_its_deadline() -> None:
    p = _problem(10, 20, 3)
    t0 = time.perf_counter()
    r = lacam.plan(p, deadline=t0 + 0.5, rng=np.random.default_rng(3), reverse=False,
                   refine=False)  # fmt: skip
    assert time.perf_counter() - t0 < 0.5 + 0.2
    assert r.status is Status.SOLVED
    assert validate_plan(p.grid, p.starts, p.goals, r.paths, labelled=True).valid


def test_the_nearest_goal_bound_is_the_cost_matrix_minimum() -> None:
    # bounds.nearest_goal (one BFS from every goal cell) against the N x N cost matrix.
    from shapec.formers.astar.bounds import nearest_goal
    from shapec.formers.astar.problem import cost_matrix, goal_distances
    from shapec.maps import random_map

    grid = random_map(24, 24, 0.2, np.random.default_rng(4))
    free = [(x, y) for y in range(24) for x in range(24) if not grid.blocked[y, x]]
    pick = np.random.default_rng(5).permutation(len(free))
    starts = tuple(free[k] for k in pick[:60])
    goals = tuple(free[k] for k in pick[60:120])
    p = GridProblem(grid, starts, goals)
    want = cost_matrix(p, goal_distances(p)).min(axis=1)
    assert np.array_equal(nearest_goal(p), want)


def test_a_node_h_is_the_sum_of_its_distances() -> None:
    # h is kept incrementally (the parent's, one up or down per moved agent, from the
    # gradient bytes): it must stay the sum of every agent's distance to its goal.
    p = _problem(10, 30, 3)
    s, gen = _search(p, 2000, 3)
    k = s.nodes
    rows = np.arange(p.n)
    want = np.array([int(gen.dist[rows, s.config(j)].sum()) for j in range(k)])
    assert k > 500 and np.array_equal(s.h[:k], want)
