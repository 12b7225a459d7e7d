"""The thesis' A* series (section 3.3.2): five shapes grown from 3 to 10 modules, vertical and
horizontal start lines, every heuristic: planning time, expansions and cost, printed beside
the thesis' Table 3.6 (time, 10 robots) and Fig. 3.27 (expansions; Tshape 10: 20,533).

Run: python benchmarks/astar_thesis.py [--timeout 2] [--heuristics a,b] [--sizes 3-10]
(all heuristics at the default 2 s limit: about 8 minutes, most of it in DNF runs)

Setting (the thesis gives no arena size): an empty 24 x 24 arena, the goal's seed on the
centre cell, the start line through that cell (vertical: top to bottom; horizontal). A shape
smaller than its example takes the example's first k modules in recruitment order; a larger
one grows the shape's long parts (listed in GROWTH). Once a heuristic runs out of time on a
shape and start, the larger sizes are not tried (DNF). The thesis' heuristics run in its own
cost units by default (its pseudocode adds raw cell distances to g counted in 0.2 steps, a
weight of 5 on h); ``euclid x1`` is the unweighted search for contrast.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from shapec.compiler.load import compile_file  # noqa: E402
from shapec.experiments.adapters import GROWTH  # noqa: E402  (the sweeps grow shapes the same way)
from shapec.formers.astar import heuristics, joint  # noqa: E402
from shapec.formers.astar.measures import path_stats  # noqa: E402
from shapec.formers.astar.problem import GridProblem, line_starts, place_goal  # noqa: E402
from shapec.formers.astar.validate import validate_plan  # noqa: E402
from shapec.maps import GridMap  # noqa: E402

#: Side of the empty square arena (a 10-module snake from the centre needs more than 16).
ARENA = 24
SHAPES = ("tshape", "hshape", "ishape", "snake", "cross")
#: Table 3.6: planning time [us] with 10 robots, vertical / horizontal start.
THESIS_T36 = {
    "tshape": (701, 26326),
    "hshape": (424, 204),
    "ishape": (166, 517),
    "snake": (2634, 3186),
    "cross": (325, 429),
}
THESIS_T35 = (
    "Table 3.5 (thesis, seconds, reconfiguration / transposition + formation): "
    "Euclid 0.27/0.15, Euclid^2 0.10/0.16, Manhattan 0.09/0.15, Manhattan tie-break 0.09/0.14, "
    "euklid_sum 1.26/DNF, euklid_avg 0.75/DNF, euklid_max 9.07/DNF, euklid_w 3.7/DNF, "
    "Dijkstra DNF/DNF (limit 5 min)"
)


def shape_cells(name: str, n: int) -> list[tuple[int, int]]:
    cells = compile_file(ROOT / "examples" / f"{name}.org").cells()
    cells = cells + GROWTH[name]
    if n > len(cells):
        raise SystemExit(f"{name} grows to at most {len(cells)} modules")
    return cells[:n]


def run_one(
    name: str, n: int, start: str, heuristic: str, weight: float | None, timeout: float
) -> dict:
    grid = GridMap.empty(ARENA, ARENA)
    at = grid.centre()
    goals = place_goal(shape_cells(name, n), at)
    p = GridProblem(grid, tuple(line_starts(start, n, grid, at)), tuple(goals))
    r = joint.plan(p, heuristic=heuristic, weight=weight, deadline=time.perf_counter() + timeout)
    row = {"status": r.status.value, "time_us": r.plan_time_s * 1e6, "exp": r.expansions}
    if r.paths is not None:
        assert validate_plan(grid, p.starts, p.goals, r.paths, sequential=True).valid
        row["cost"] = path_stats(r.paths, sequential=True)["cost"]
    return row


def fmt(row: dict | None) -> str:
    if row is None or row["status"] not in ("EXACT", "SOLVED"):
        return f"{'DNF':>22}"
    return f"{row['time_us']:>9.0f}us {row['exp']:>6} {row['cost']:>4.1f}"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--timeout", type=float, default=2.0, help="seconds per plan (DNF after)")
    ap.add_argument("--heuristics", default=",".join(heuristics.NAMES) + ",euclid x1",
                    help="names; 'NAME xW' sets the weight (default: the heuristic's own)")
    ap.add_argument("--sizes", default="3-10")
    args = ap.parse_args()
    lo, hi = (int(v) for v in args.sizes.split("-"))
    runs = []
    for h in args.heuristics.split(","):
        name, _, w = h.partition(" x")
        runs.append((h, name, float(w) if w else None))
    results: dict[tuple, dict | None] = {}
    print(f"joint A*, {ARENA}x{ARENA} arena, limit {args.timeout} s a plan")
    print("each cell: planning time, expansions, cost (0.2 a move)")
    for label, h, w in runs:
        print(f"\n== heuristic {label}")
        for start in ("vertical", "horizontal"):
            print(f"  {start:10} " + " ".join(f"{'n=' + str(n):>22}" for n in range(lo, hi + 1)))
            for shape in SHAPES:
                dnf = False
                cells = []
                for n in range(lo, hi + 1):
                    row = None if dnf else run_one(shape, n, start, h, w, args.timeout)
                    dnf = dnf or row is None or row["status"] not in ("EXACT", "SOLVED")
                    results[(label, start, shape, n)] = row
                    cells.append(fmt(row))
                print(f"  {shape:10} " + " ".join(cells), flush=True)
    print("\n== Table 3.6 beside ours: planning time [us], 10 robots, vertical / horizontal")
    print(f"  {'shape':8} {'thesis':>14} " + " ".join(f"{label[:15]:>15}" for label, _, _ in runs))
    for shape in SHAPES:
        cols = []
        for label, _, _ in runs:
            pair = [results.get((label, s, shape, 10)) for s in ("vertical", "horizontal")]
            cols.append(
                "/".join(
                    "DNF"
                    if r is None or r["status"] not in ("EXACT", "SOLVED")
                    else f"{r['time_us']:.0f}"
                    for r in pair
                )
            )
        t = THESIS_T36[shape]
        print(f"  {shape:8} {t[0]:>6}/{t[1]:<7} " + " ".join(f"{c:>15}" for c in cols))
    print("\n== Fig. 3.27 beside ours: expansions by size, horizontal start")
    print("  thesis: Tshape with 10 robots 20,533 expansions (the only value it prints)")
    for label, _, _ in runs:
        row = []
        for n in range(lo, hi + 1):
            r = results.get((label, "horizontal", "tshape", n))
            row.append("DNF" if r is None or r["status"] not in ("EXACT", "SOLVED")
                       else str(r["exp"]))  # fmt: skip
        print(f"  tshape {label:20} " + " ".join(f"{v:>7}" for v in row))
    print("\n" + THESIS_T35)


if __name__ == "__main__":
    main()
