"""A* plans executed in the DAM's physics (``--execute``): the compare preset's A* runs only.

Expands ``shapec sweep --preset compare`` and runs its A* cells (scalable planner, DAM starts,
executed): per shape and start, how many plans the robots executed within the limit, the
mean executed formation time of those, how many schedules were turn-aware, and the plan's and
the executed schedule's steps. Target: at least 95% executed.

    python benchmarks/astar_execute.py [--seeds N] [--first-seed S] [--jobs 2] [--shapes a b]
    python benchmarks/astar_execute.py --first-seed 10 --cut lizard:10 --cut snowflake:10

``--first-seed`` runs other seeds than the preset's (held-out cases); ``--cut NAME:N`` adds a
shipped organism cut to its first N modules (the DAM layout has 10 robots: N <= 10).
"""

from __future__ import annotations

import argparse
import dataclasses
import statistics
import time
from collections import defaultdict
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

from shapec.experiments.adapters import run_former
from shapec.experiments.presets import load_preset
from shapec.experiments.spec import OrganismRef, RunSpec, expand
from shapec.experiments.worker import RunContext
from shapec.ranges import Seeds


def one(run: RunSpec) -> tuple[str, str, int, str, float, str, int, int]:
    row = run_former(run, RunContext(record_path=None, seed=run.seed))
    start = dict(run.placement).get("start", "")
    return (run.organism, str(start), run.seed, str(row.get("exec_status")),
            float(row.get("sim_time_s") or 0.0), str(row.get("schedule")),
            int(row.get("plan_steps") or 0), int(row.get("schedule_steps") or 0))  # fmt: skip


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=0, help="first N seeds (0: the preset's)")
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--shapes", nargs="+", default=None)
    ap.add_argument("--first-seed", type=int, default=0, help="seeds from S (default 0)")
    ap.add_argument("--cut", action="append", default=[], metavar="NAME:N",
                    help="also a shipped organism cut to its first N modules")  # fmt: skip
    args = ap.parse_args()
    spec = load_preset("compare")
    shipped = Path(spec.organisms[0].path).parent
    cuts = []
    for text in args.cut:
        name, _, modules = text.partition(":")
        cuts.append(OrganismRef(name, str(shipped / f"{name}.org"), int(modules)))
    count = args.seeds or len(spec.seeds)
    spec = dataclasses.replace(
        spec, organisms=spec.organisms + tuple(cuts),
        seeds=Seeds(args.first_seed, args.first_seed + count),
    )  # fmt: skip
    runs = [r for r in expand(spec) if r.algo == "astar"]
    if args.shapes:
        runs = [r for r in runs if r.organism in args.shapes]
    t0 = time.perf_counter()
    with ProcessPoolExecutor(args.jobs) as pool:
        rows = list(pool.map(one, runs))
    cells: dict[tuple[str, str], list[tuple]] = defaultdict(list)
    for r in rows:
        cells[(r[0], r[1])].append(r)
    print(f"{'shape':<8} {'start':<7} {'executed':>9} {'mean s':>7} {'turn-aware':>10} "
          f"{'plan steps':>10} {'schedule':>8}  failed seeds")  # fmt: skip
    for (shape, start), got in cells.items():
        ok = [r[4] for r in got if r[3] == "formed"]
        bad = [r[2] for r in got if r[3] != "formed"]
        mean = f"{statistics.mean(ok):7.1f}" if ok else "      -"
        aware = sum(r[5] == "turn-aware" for r in got)
        plan = statistics.mean(r[6] for r in got)
        sched = statistics.mean(r[7] for r in got)
        print(f"{shape:<8} {start:<7} {len(ok):>4}/{len(got):<4} {mean} {aware:>6}/{len(got):<3} "
              f"{plan:>10.1f} {sched:>8.1f}  {bad or ''}")  # fmt: skip
    done = sum(r[3] == "formed" for r in rows)
    aware = [r for r in rows if r[5] == "turn-aware"]
    ratio = statistics.mean(r[7] / max(r[6], 1) for r in aware) if aware else float("nan")
    print(f"all: {done}/{len(rows)} executed ({100 * done / max(len(rows), 1):.1f}%), "
          f"{len(aware)} turn-aware schedules, schedule/plan steps {ratio:.2f}, "
          f"{time.perf_counter() - t0:.0f} s wall")  # fmt: skip


if __name__ == "__main__":
    main()
