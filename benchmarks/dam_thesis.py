"""The thesis' DAM experiments with our former, printed beside the thesis' Tables 3.2-3.4.

For every thesis shape: ``--seeds`` seeded runs (default 40) with 10 robots from a random start
and from the two-line start, and at rule Five (5 x modules) from a random start; completion rate
within the time limit, mean and minimum formation time, mean distance per robot (metres, robot
side 10 cm) and redundant recruits. Then Table 3.4: Cross with 10 robots and the seed right,
left, right-bottom, left-top. The variant is chosen with --approach/--recruit (the thesis:
``--approach pcontrol --recruit sequential``); ``--param NAME=VALUE`` overrides the config.
Targets: at least 97% formed within 400 s at rule Five for every shape, mean times no worse
than Table 3.3.

    python benchmarks/dam_thesis.py [--seeds 40] [--first-seed 0] [--approach se2|pcontrol]
        [--jobs 2] [--tables 3.3 3.4]
"""

from __future__ import annotations

import argparse
import dataclasses
import statistics
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

from shapec.compiler.load import compile_file
from shapec.formers.dam.config import DamConfig, apply_params
from shapec.formers.dam.harness import run_dam
from shapec.formers.dam.validate import validate

EXAMPLES = Path(__file__).resolve().parent.parent / "examples"
SHAPES = ("tshape", "hshape", "ishape", "snake", "cross")
#: Table 3.2 best time [s]; Table 3.3 mean time with 10 robots, non-random / random start [s].
BEST = {"tshape": 70, "snake": 82, "ishape": 92, "cross": 94, "hshape": 98}
MEAN = {"tshape": (146, 156), "hshape": (176, 212), "ishape": (194, 234),
        "snake": (134, 182), "cross": (172, 200)}  # fmt: skip
#: Table 3.4: Cross, 10 robots: mean distance [m], mean time [s], min time [s].
SEED_PLACES = {"right": (23.68, 138, 101), "left": (24.57, 145, 97),
               "right-bottom": (28.8, 169, 110), "left-top": (31.18, 179, 101)}  # fmt: skip


def one(job: tuple[str, DamConfig, int]) -> tuple[str, float, float, int, bool]:
    name, cfg, seed = job
    r = run_dam(compile_file(EXAMPLES / f"{name}.org"), cfg, seed)
    dist = statistics.mean(x["distance_m"] for x in r.robot_stats)
    red = r.organism_stats["redundant_recruits"]
    return r.status, r.sim_time, dist, red, validate(r).valid


def batch(pool, name: str, cfg: DamConfig, seeds: range) -> dict[str, float]:
    rows = list(pool.map(one, [(name, cfg, s) for s in seeds]))
    formed = [r for r in rows if r[0] == "formed"]
    times = [r[1] for r in rows]
    return {
        "rate": len(formed) / len(rows),
        "mean": statistics.mean(times),  # time-outs count as the limit
        "min": min(times),
        "dist": statistics.mean(r[2] for r in rows),
        "red": statistics.mean(r[3] for r in rows),
        "invalid": sum(not r[4] for r in rows),
    }


def fmt(b: dict[str, float]) -> str:
    bad = f" INVALID {b['invalid']}" if b["invalid"] else ""
    return (f"{100 * b['rate']:5.1f}% {b['mean']:6.1f} {b['min']:6.1f} {b['dist']:6.2f} "
            f"{b['red']:5.1f}{bad}")  # fmt: skip


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=40)
    ap.add_argument("--first-seed", type=int, default=0, help="seeds first .. first + seeds - 1")
    ap.add_argument("--approach", default="se2")
    ap.add_argument("--recruit", default="sequential")
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--shapes", nargs="+", default=list(SHAPES))
    ap.add_argument("--param", action="append", default=[])
    ap.add_argument("--tables", nargs="+", choices=["3.3", "3.4"], default=["3.3", "3.4"])
    ap.add_argument("--no-seed-table", action="store_true", help="same as --tables 3.3")
    args = ap.parse_args()
    tables = ["3.3"] if args.no_seed_table else args.tables
    seeds = range(args.first_seed, args.first_seed + args.seeds)
    base = apply_params(DamConfig(approach=args.approach, recruit=args.recruit), args.param)
    t0 = time.perf_counter()
    print(f"DAM {args.approach}/{args.recruit}, seeds {seeds.start}-{seeds.stop - 1}, arena "
          f"{base.arena_for(10)[0]:g} (10 robots); columns: formed%, mean s, min s, "
          "mean distance m, redundant recruits")  # fmt: skip
    head = f"{'shape':8} | {'10 robots, random':33} | {'10 robots, two lines':33} | "
    if "3.3" in tables:
        print(head + f"{'rule Five, random':33} | thesis 3.3 random/lines, 3.2 best")
    with ProcessPoolExecutor(args.jobs) as pool:
        for name in args.shapes if "3.3" in tables else ():
            rnd = batch(pool, name, dataclasses.replace(base, robots=10), seeds)
            lines = batch(pool, name, dataclasses.replace(base, robots=10, start="lines"), seeds)
            five = batch(pool, name, dataclasses.replace(base, robots=0), seeds)
            m = MEAN[name]
            print(f"{name:8} | {fmt(rnd):33} | {fmt(lines):33} | {fmt(five):33} | "
                  f"{m[1]} / {m[0]}, {BEST[name]}", flush=True)  # fmt: skip
        if "3.4" in tables:
            print("\nTable 3.4, Cross, 10 robots: ours (formed%, mean s, min s, distance m, "
                  "redundant) | thesis (distance m, mean s, min s)")  # fmt: skip
            for place, ref in SEED_PLACES.items():
                cfg = dataclasses.replace(base, robots=10, seed_at=place)
                b = batch(pool, "cross", cfg, seeds)
                print(f"{place:12} | {fmt(b):33} | {ref[0]} / {ref[1]} / {ref[2]}", flush=True)
    print(f"\n{time.perf_counter() - t0:.0f} s wall")


if __name__ == "__main__":
    main()
