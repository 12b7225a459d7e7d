"""Approach planner: time per query and success rate around organisms, with sensed robots.

Queries go from random free starts to the docking goals in front of the organism's free
sides (one robot size in front of the docking cell), with 30 robots scattered around as
obstacles (kept clear of start and goal). Prints, per organism size, how many queries found a
path, why the others did not, and the median / 90th percentile / maximum time per query.

    python benchmarks/approach_speed.py [--queries N]
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from shapec.formers.dam.geometry import side_geometry
from shapec.sim.approach import ApproachPlanner


def organism(
    modules: int, rng: np.random.Generator, at: tuple[int, int]
) -> list[tuple[float, float]]:
    """A random tree-shaped lattice organism grown from ``at``."""
    cells = [at]
    while len(cells) < modules:
        x, y = cells[rng.integers(len(cells))]
        dx, dy = ((1, 0), (-1, 0), (0, 1), (0, -1))[rng.integers(4)]
        if (x + dx, y + dy) not in cells:
            cells.append((x + dx, y + dy))
    return [(float(x), float(y)) for x, y in cells]


def goals_of(cells: list[tuple[float, float]]) -> list[np.ndarray]:
    taken = set(cells)
    out = []
    for c in cells:
        for side in range(4):
            _, _, goal, dock = side_geometry(c[0], c[1], 0, side, 1.0)
            if dock[:2] not in taken:
                out.append(np.array(goal[:2]))
    return out


def run(modules: int, size: float, queries: int, seed: int) -> None:
    rng = np.random.default_rng(seed)
    cells = organism(modules, rng, (int(size // 2), int(size // 2)))
    arr = np.array(cells)
    goals = goals_of(cells)
    planner = ApproachPlanner(size, size, seed=seed)
    planner.plan((1.0, 1.0, 0.0), (2.0, 2.0, 0.0))  # imports and first-use costs
    times, solved = [], 0
    for _ in range(queries):
        goal = goals[rng.integers(len(goals))]
        while True:
            start = rng.uniform(1.0, size - 1.0, 2)
            if np.min(np.max(np.abs(arr - start), axis=1)) > 1.3 and np.hypot(*(start - goal)) > 2:
                break
        robots = rng.uniform(1.0, size - 1.0, (30, 2))
        keep = (np.hypot(*(robots - start).T) > 1.2) & (np.hypot(*(robots - goal).T) > 1.6)
        keep &= np.min(np.max(np.abs(robots[:, None] - arr[None]), axis=2), axis=1) > 1.0
        t0 = time.perf_counter()
        path = planner.plan((*start, 0.0), (*goal, 0.0), blocked_cells=cells, robots=robots[keep])
        times.append(time.perf_counter() - t0)
        solved += path is not None
    ms = np.array(times) * 1e3
    why = {k.value: v for k, v in planner.counts.items() if v and k.value != "exact"}
    print(
        f"{modules:>7} {size:>5.0f} {solved:>4}/{queries:<4} {np.median(ms):>7.2f} "
        f"{np.percentile(ms, 90):>7.2f} {ms.max():>7.2f}  {why or ''}"
    )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--queries", type=int, default=200)
    args = ap.parse_args()
    print(f"{'modules':>7} {'arena':>5} {'solved':>9} {'median':>7} {'p90':>7} {'max':>7}  (ms)")
    run(7, 20.0, args.queries, seed=1)
    run(50, 30.0, args.queries, seed=2)


if __name__ == "__main__":
    main()
