"""A* plans executed in the DAM's physics (``--execute``): the compare preset's A* runs only.

Expands ``shapec sweep --preset compare`` and runs its A* cells (scalable planner, DAM starts,
executed): per shape and start, how many plans the robots executed within the limit, and
the mean executed formation time of those. Target: at least 95% executed.

    python benchmarks/astar_execute.py [--seeds N] [--jobs 2] [--shapes a b]
"""

from __future__ import annotations

import argparse
import statistics
import time
from collections import defaultdict
from concurrent.futures import ProcessPoolExecutor

from shapec.experiments.adapters import run_former
from shapec.experiments.presets import load_preset
from shapec.experiments.spec import RunSpec, expand
from shapec.experiments.worker import RunContext


def one(run: RunSpec) -> tuple[str, str, int, str, float]:
    row = run_former(run, RunContext(record_path=None, seed=run.seed))
    start = dict(run.placement).get("start", "")
    return (run.organism, str(start), run.seed, str(row.get("exec_status")),
            float(row.get("sim_time_s") or 0.0))  # fmt: skip


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=0, help="first N seeds (0: the preset's)")
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--shapes", nargs="+", default=None)
    args = ap.parse_args()
    spec = load_preset("compare")
    runs = [r for r in expand(spec) if r.algo == "astar"]
    if args.shapes:
        runs = [r for r in runs if r.organism in args.shapes]
    if args.seeds:
        runs = [r for r in runs if r.seed < args.seeds]
    t0 = time.perf_counter()
    with ProcessPoolExecutor(args.jobs) as pool:
        rows = list(pool.map(one, runs))
    cells: dict[tuple[str, str], list[tuple[str, float]]] = defaultdict(list)
    for shape, start, _seed, status, t in rows:
        cells[(shape, start)].append((status, t))
    print(f"{'shape':<8} {'start':<7} {'executed':>9} {'mean s':>7}  failed seeds")
    for (shape, start), got in cells.items():
        ok = [t for s, t in got if s == "formed"]
        bad = [r[2] for r in rows if r[0] == shape and r[1] == start and r[3] != "formed"]
        mean = f"{statistics.mean(ok):7.1f}" if ok else "      -"
        print(f"{shape:<8} {start:<7} {len(ok):>4}/{len(got):<4} {mean}  {bad or ''}")
    done = sum(r[3] == "formed" for r in rows)
    print(f"all: {done}/{len(rows)} executed ({100 * done / max(len(rows), 1):.1f}%), "
          f"{time.perf_counter() - t0:.0f} s wall")  # fmt: skip


if __name__ == "__main__":
    main()
