"""Approach planners: time per query and success rate around organisms, with sensed robots.

Queries go from random free starts to the docking goals in front of the organism's free
sides (one robot size in front of the docking cell, facing it), with 30 robots scattered
around as obstacles (kept clear of start and goal). Prints, per planner and organism, how many
queries found a path, why the others did not, the mean / median / 90th percentile / maximum
time per query and the mean path length of the solved ones. Both planners plan for the square
footprint with the same collision model and motions (turn in place, drive straight; the last
run straight in from the pre-dock pose): ``se2`` (``LatticePlanner``: lattice search and
smoothing; the default), ``ompl`` (``OmplPlanner``: OMPL RRTConnect over SE2StateSpace with a
turn-drive-turn motion validator). The ``notched`` organisms are combs whose docking goals sit
in one-cell channels between two docked modules (the gaps of issue 11); ``hemmed start`` rings
each start with 12 robots, so that no query is feasible. Every returned path is re-checked with
``SquareFootprint.path_free``; a path that fails counts as ``bad``.

    python benchmarks/approach_speed.py [--queries N] [--planners se2,ompl] [--ompl-range R]
"""

from __future__ import annotations

import argparse
import math
import time

import numpy as np

from shapec.formers.dam.geometry import side_geometry
from shapec.sim.approach import OmplPlanner
from shapec.sim.lattice_approach import LatticePlanner


def organism(
    modules: int, rng: np.random.Generator, at: tuple[int, int]
) -> list[tuple[float, float]]:
    """A random tree-shaped lattice organism grown from ``at`` (off the integer grid)."""
    cells = [at]
    while len(cells) < modules:
        x, y = cells[rng.integers(len(cells))]
        dx, dy = ((1, 0), (-1, 0), (0, 1), (0, -1))[rng.integers(4)]
        if (x + dx, y + dy) not in cells:
            cells.append((x + dx, y + dy))
    return [(float(x) + 0.3, float(y) + 0.7) for x, y in cells]


def comb(teeth: int, at: tuple[int, int]) -> list[tuple[float, float]]:
    """A spine with teeth of length 2 on every other cell: one-cell channels between them."""
    x0, y0 = at
    cells = [(x0 + k, y0) for k in range(2 * teeth - 1)]
    for k in range(0, 2 * teeth - 1, 2):
        cells += [(x0 + k, y0 + 1), (x0 + k, y0 + 2)]
    return [(float(x) + 0.3, float(y) + 0.7) for x, y in cells]


def goals_of(cells: list[tuple[float, float]], notched: bool = False) -> list[np.ndarray]:
    """Approach poses (x, y, heading facing the organism) in front of free docking cells; with
    ``notched`` only those whose docking cell has organism cells on both sides."""
    taken = {(round(x, 6), round(y, 6)) for x, y in cells}
    out = []
    for cx, cy in cells:
        for side in range(4):
            _, _, goal, dock = side_geometry(cx, cy, 0, side, 1.0)
            d = (round(dock[0] - cx), round(dock[1] - cy))
            key = (round(dock[0], 6), round(dock[1], 6))
            if key in taken or (round(goal[0], 6), round(goal[1], 6)) in taken:
                continue
            if notched:
                left = (round(dock[0] - d[1], 6), round(dock[1] + d[0], 6))
                right = (round(dock[0] + d[1], 6), round(dock[1] - d[0], 6))
                if left not in taken or right not in taken:
                    continue
            out.append(np.array(goal))
    return out


def run(
    name: str,
    kind: str,
    cells,
    size: float,
    queries: int,
    seed: int,
    notched: bool = False,
    hemmed: bool = False,
    rrt_range: float = 0.0,
) -> None:
    """One table row; ``hemmed``: the start is ringed by 12 robots (no way out for the square),
    so every query is infeasible and the row shows what a planner spends to find out."""
    rng = np.random.default_rng(seed)
    arr = np.array(cells)
    goals = goals_of(cells, notched)
    planner: LatticePlanner | OmplPlanner
    if kind == "se2":
        planner = LatticePlanner(size, size, seed=seed)
    else:
        planner = OmplPlanner(size, size, seed=seed, rrt_range=rrt_range)
    planner.plan((1.5, 1.5, 0.0), (8.0, 3.0, 0.0), robots=np.array([[4.5, 2.0]]))  # first use
    planner.counts = dict.fromkeys(planner.counts, 0)
    times, lengths, solved, bad = [], [], 0, 0
    for _ in range(queries):
        goal = goals[rng.integers(len(goals))]
        while True:
            start = rng.uniform(1.0, size - 1.0, 2)
            near = np.min(np.max(np.abs(arr - start), axis=1))
            clear = 4.0 if hemmed else 1.3  # a ring of robots fits between start and organism
            far = np.min(start) > 3.5 and np.max(start) < size - 3.5 if hemmed else True
            if near > clear and far and np.hypot(*(start - goal[:2])) > 2:
                break
        robots = rng.uniform(1.0, size - 1.0, (30, 2))
        keep = (np.hypot(*(robots - start).T) > 1.2) & (np.hypot(*(robots - goal[:2]).T) > 2.6)
        keep &= np.min(np.max(np.abs(robots[:, None] - arr[None]), axis=2), axis=1) > 1.0
        if hemmed:
            ring = np.linspace(0.0, 2.0 * math.pi, 12, endpoint=False)
            robots = start + 2.2 * np.stack([np.cos(ring), np.sin(ring)], axis=1)
            keep = np.ones(len(robots), dtype=bool)
        phi = float(rng.uniform(-math.pi, math.pi))
        t0 = time.perf_counter()
        path = planner.plan((*start, phi), tuple(goal), blocked_cells=cells, robots=robots[keep])
        times.append(time.perf_counter() - t0)
        if path is not None:
            solved += 1
            lengths.append(float(np.sum(np.hypot(*np.diff(path, axis=0).T))))
            near = planner.drop_touching(robots[keep], (start[0], start[1]))
            bad += not planner.path_free(path, phi, float(goal[2]), arr, near)
    ms = np.array(times) * 1e3
    why = {k.value: v for k, v in planner.counts.items() if v and k.value != "exact"}
    length = f"{np.mean(lengths):.1f}" if lengths else "-"
    print(
        f"{name:<12} {kind:<8} {len(cells):>7} {size:>5.0f} {solved:>4}/{queries:<4} "
        f"{ms.mean():>7.2f} {np.median(ms):>7.2f} {np.percentile(ms, 90):>7.2f} "
        f"{ms.max():>7.2f} {length:>6} {bad:>3}  {why or ''}"
    )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--queries", type=int, default=200)
    ap.add_argument("--planners", default="se2,ompl", help="comma-separated: se2, ompl")
    ap.add_argument("--ompl-range", type=float, default=0.0,
                    help="RRTConnect's range (0: OMPL's default)")  # fmt: skip
    args = ap.parse_args()
    kinds = [k.strip() for k in args.planners.split(",") if k.strip()]
    unknown = sorted(set(kinds) - {"se2", "ompl"})
    if unknown:
        ap.error(f"--planners: unknown planner {', '.join(unknown)}")
    print(f"{'organism':<12} {'plan':<8} {'modules':>7} {'arena':>5} {'solved':>9} "
          f"{'mean':>7} {'median':>7} {'p90':>7} {'max':>7} {'length':>6} {'bad':>3}"
          "  (ms)")  # fmt: skip
    for kind in kinds:
        rng = np.random.default_rng(1)
        r = args.ompl_range
        run("random tree", kind, organism(7, rng, (10, 10)), 20.0, args.queries, 1, rrt_range=r)
        rng = np.random.default_rng(2)
        tree = organism(50, rng, (15, 15))
        run("random tree", kind, tree, 30.0, args.queries, 2, rrt_range=r)
        run("notched", kind, comb(6, (9, 14)), 30.0, args.queries, 3, notched=True, rrt_range=r)
        few = max(args.queries // 5, 1)
        run("hemmed start", kind, tree, 30.0, few, 4, hemmed=True, rrt_range=r)


if __name__ == "__main__":
    main()
