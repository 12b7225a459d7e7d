"""The ``scalable`` planner at N = 10 ... 1000 robots: time, sum of costs and makespan against
their lower bounds, on empty and 10%-obstacle maps, for dense goal blocks and for organisms.

Run: python benchmarks/astar_scale.py [--sizes 10,20,50,100,300,1000] [--seeds 3]

Each instance: a square map of side max(10, ceil(2 sqrt(N))) (so 100 robots get 20 x 20 and
1000 get 64 x 64), empty or with 10% obstacles drawn with a seeded generator keeping the free
space connected (goal cells are kept free); N starts drawn uniformly from the free cells; the
goal is either a dense block (a square of N cells in the middle) or an organism (a comb: a
spine with teeth, a tree on the lattice). Every plan is re-checked by the validator. The
targets of issue 4 are checked at the end: 100 robots, 20 x 20, dense block: < 1 s, sum of
costs within 5% of its bound, makespan within 2 of its bound; 1000 robots on 64 x 64: < 30 s,
valid.
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from shapec.formers.astar import scalable  # noqa: E402
from shapec.formers.astar.measures import path_stats  # noqa: E402
from shapec.formers.astar.problem import (  # noqa: E402
    GridProblem,
    cost_matrix,
    goal_distances,
    lower_bounds,
    random_starts,
)
from shapec.formers.astar.validate import validate_plan  # noqa: E402
from shapec.lattice import Cell  # noqa: E402
from shapec.maps import GridMap, random_map  # noqa: E402


def side_for(n: int) -> int:
    return max(10, math.ceil(2 * math.sqrt(n)))


def dense_block(n: int, side: int) -> list[Cell]:
    k = math.ceil(math.sqrt(n))
    x0 = y0 = (side - k) // 2
    return [(x0 + i % k, y0 + i // k) for i in range(n)]


def comb(n: int, side: int) -> list[Cell]:
    """A spine along a row with teeth hanging down every other column: a lattice tree."""
    width = side - 4
    teeth = math.ceil(width / 2)
    length = max(1, math.ceil((n - width) / teeth))
    y0 = max(1, (side - length - 1) // 2)
    cells = [(2 + i, y0) for i in range(width)]
    for d in range(1, length + 1):
        cells += [(2 + 2 * t, y0 + d) for t in range(teeth)]
    if len(cells) < n:
        raise SystemExit(f"comb of {n} does not fit a {side} map")
    return cells[:n]


def instance(n: int, obstacles: float, goal: str, seed: int) -> GridProblem:
    rng = np.random.default_rng(seed)
    side = side_for(n)
    goals = dense_block(n, side) if goal == "block" else comb(n, side)
    grid = GridMap.empty(side, side)
    if obstacles > 0:
        grid = random_map(side, side, obstacles, rng)
        blocked = grid.blocked.copy()
        for x, y in goals:  # freeing cells cannot disconnect the free space
            blocked[y, x] = False
        grid = GridMap(blocked, grid.name)
    return GridProblem(grid, tuple(random_starts(n, grid, rng)), tuple(goals))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", default="10,20,50,100,300,1000")
    ap.add_argument("--seeds", type=int, default=3)
    args = ap.parse_args()
    sizes = [int(v) for v in args.sizes.split(",")]
    head = (f"{'N':>5} {'map':>9} {'goal':>6} {'seed':>4} {'time s':>7} {'makespan':>8} "
            f"{'LB':>4} {'SoC':>7} {'LB':>7} {'gap':>6} {'method':>6} valid")  # fmt: skip
    print(head)
    rows = []
    for n in sizes:
        for obstacles in (0.0, 0.1):
            for goal in ("block", "organism"):
                for seed in range(args.seeds):
                    p = instance(n, obstacles, goal, seed)
                    t0 = time.perf_counter()
                    r = scalable.plan(p, deadline=t0 + 300)
                    wall = time.perf_counter() - t0
                    b = lower_bounds(cost_matrix(p, goal_distances(p)))
                    ok = (
                        r.paths is not None
                        and validate_plan(p.grid, p.starts, p.goals, r.paths).valid
                    )
                    s = path_stats(r.paths, sequential=False) if r.paths is not None else None
                    gap = (s["sum_of_costs"] / b.soc - 1) if s and b.soc else 0.0
                    side = p.grid.width
                    label = f"{side}x{side}" + ("+10%" if obstacles else "")
                    rows.append((n, obstacles, goal, side, wall, s, b, ok))
                    print(
                        f"{n:>5} {label:>9} {goal[:6]:>6} {seed:>4} {wall:>7.3f} "
                        f"{s['makespan'] if s else '-':>8} {b.makespan:>4} "
                        f"{s['sum_of_costs'] if s else '-':>7} {b.soc:>7} {gap:>6.1%} "
                        f"{r.message[:6]:>6} {'yes' if ok else 'NO'}",
                        flush=True,
                    )
    print("\nissue 4 targets:")
    t100 = [r for r in rows if r[0] == 100 and r[2] == "block" and r[1] == 0 and r[3] == 20]
    if t100:
        worst_t = max(r[4] for r in t100)
        worst_gap = max(r[5]["sum_of_costs"] / r[6].soc - 1 for r in t100)
        worst_mk = max(r[5]["makespan"] - r[6].makespan for r in t100)
        print(f"  100 robots, 20x20, dense block: worst time {worst_t:.3f} s (< 1), worst SoC gap "
              f"{worst_gap:.1%} (<= 5%), worst makespan excess {worst_mk} (<= 2), all valid: "
              f"{all(r[7] for r in t100)}")  # fmt: skip
    t1000 = [r for r in rows if r[0] == 1000 and r[3] == 64]
    if t1000:
        print(f"  1000 robots, 64x64: worst time {max(r[4] for r in t1000):.3f} s (< 30), all "
              f"valid: {all(r[7] for r in t1000)}")  # fmt: skip


if __name__ == "__main__":
    main()
