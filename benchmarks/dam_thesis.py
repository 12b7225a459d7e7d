"""The thesis' DAM experiments with our former, printed beside the thesis' Tables 3.2-3.4.

For every thesis shape: ``--seeds`` seeded runs (default 40) with 10 robots from a random start
and from the two-line start, and at rule Five (5 x modules) from a random start; completion rate
within the time limit, mean and minimum formation time, mean distance per robot (metres, robot
side 10 cm) and redundant recruits. Then Table 3.4: Cross with 10 robots and the seed right,
left, right-bottom, left-top. The variant is chosen with --approach/--recruit (the thesis:
``--approach pcontrol --recruit sequential``); ``--param NAME=VALUE`` overrides the config.
Targets: at least 97% formed within 400 s at rule Five for every shape, mean times no worse
than Table 3.3. ``--waits`` adds, under each 10-robot cell, why its runs take long: the seeds
that timed out, the wait from a docking (or the start) to the next robot recruited, by recruit
number, and free robots that stood still (Flocking or Recover, under 0.5 sizes in 10 s) for 20 s
or more.

    python benchmarks/dam_thesis.py [--seeds 40] [--first-seed 0] [--approach se2|pcontrol]
        [--jobs 2] [--tables 3.3 3.4] [--columns random lines five] [--waits]
"""

from __future__ import annotations

import argparse
import dataclasses
import statistics
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from typing import Any

import numpy as np

from shapec.compiler.load import compile_file
from shapec.formers.dam.config import DamConfig, apply_params
from shapec.formers.dam.harness import run_dam
from shapec.formers.dam.metrics import DamResult
from shapec.formers.dam.validate import validate
from shapec.sim import compiled
from shapec.trace import SimTrace

EXAMPLES = Path(__file__).resolve().parent.parent / "examples"
SHAPES = ("tshape", "hshape", "ishape", "snake", "cross")
#: Table 3.2 best time [s]; Table 3.3 mean time with 10 robots, non-random / random start [s].
BEST = {"tshape": 70, "snake": 82, "ishape": 92, "cross": 94, "hshape": 98}
MEAN = {"tshape": (146, 156), "hshape": (176, 212), "ishape": (194, 234),
        "snake": (134, 182), "cross": (172, 200)}  # fmt: skip
#: Table 3.4: Cross, 10 robots: mean distance [m], mean time [s], min time [s].
SEED_PLACES = {"right": (23.68, 138, 101), "left": (24.57, 145, 97),
               "right-bottom": (28.8, 169, 110), "left-top": (31.18, 179, 101)}  # fmt: skip
#: Table 3.3's columns: their swarm size (0: rule Five) and start.
COLUMNS: dict[str, dict[str, Any]] = {
    "random": {"robots": 10},
    "lines": {"robots": 10, "start": "lines"},
    "five": {"robots": 0},
}


Row = tuple[str, float, float, int, bool, int, list[float], list[tuple[int, float]]]


def one(job: tuple[str, DamConfig, int]) -> Row:
    name, cfg, seed = job
    r = run_dam(compile_file(EXAMPLES / f"{name}.org"), cfg, seed)
    dist = statistics.mean(x["distance_m"] for x in r.robot_stats)
    red = r.organism_stats["redundant_recruits"]
    return (r.status, r.sim_time, dist, red, validate(r).valid, seed, waits(r),
            still(r.trace))  # fmt: skip


def waits(r: DamResult) -> list[float]:
    """Seconds from each docking (or the start) to the next robot recruited; a run that timed
    out waiting ends with the wait it was still in (cut at the limit)."""
    out, since, busy = [], 0.0, False
    for e in r.trace.events:
        if e.kind == "recruit":
            out.append(e.time - since)
            busy = True
        elif e.kind == "docked":
            since, busy = e.time, False
    if r.status != "formed" and not busy:
        out.append(r.sim_time - since)
    return out


def still(trace: SimTrace, window: float = 10.0, moved: float = 0.5) -> list[tuple[int, float]]:
    """(robot, seconds) for each free robot (Flocking or Recover) that moved less than
    ``moved`` sizes in ``window`` s for 20 s or more of the run (stuck somewhere)."""
    free = [trace.state_names.index(s) for s in ("Flocking", "Recover")]
    w = round(window / (trace.times[1] - trace.times[0]))
    if len(trace.times) <= w:
        return []
    xy = trace.poses[:, :, :2]
    short = np.linalg.norm(xy[w:] - xy[:-w], axis=2) < moved
    short &= np.isin(trace.states[:-w], free) & np.isin(trace.states[w:], free)
    secs = short.sum(axis=0) * (trace.times[1] - trace.times[0])
    return [(int(i), float(secs[i])) for i in np.flatnonzero(secs >= 20.0)]


def batch(pool, name: str, cfg: DamConfig, seeds: range) -> dict[str, Any]:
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
        "rows": rows,
    }


def why_slow(b: dict[str, Any]) -> str:
    """The --waits lines of one cell."""
    rows: list[Row] = b["rows"]
    late = [r[5] for r in rows if r[0] != "formed"]
    by_k: dict[int, list[float]] = {}
    for r in rows:
        for k, w in enumerate(r[6]):
            by_k.setdefault(k, []).append(w)
    cols = ", ".join(f"{k + 1}: {statistics.mean(v):.0f}/{np.percentile(v, 90):.0f}/{max(v):.0f}"
                     for k, v in sorted(by_k.items()))  # fmt: skip
    stuck = [f"seed {r[5]} robot {i} {s:.0f} s" for r in rows for i, s in r[7]]
    return (
        f"    time-outs: {late or 'none'}; wait for recruit k, mean/p90/max s: {cols}\n"
        f"    free robots standing still >= 20 s: {', '.join(stuck) or 'none'}"
    )


def fmt(b: dict[str, Any]) -> str:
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
    ap.add_argument("--waits", action="store_true", help="why the 10-robot runs take long")
    ap.add_argument("--columns", nargs="+", choices=COLUMNS, default=list(COLUMNS),
                    help="Table 3.3 columns to run (an arena re-fit needs random)")  # fmt: skip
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
    # Each worker runs many runs: the compiled kernels (numba) load once a worker and every
    # run uses them (the same results, bit for bit; shapec.sim.compiled).
    with ProcessPoolExecutor(args.jobs, initializer=compiled.many_runs) as pool:
        for name in args.shapes if "3.3" in tables else ():
            got = {
                col: batch(pool, name, dataclasses.replace(base, **COLUMNS[col]), seeds)
                for col in COLUMNS
                if col in args.columns
            }
            m = MEAN[name]
            cells = " | ".join(f"{fmt(got[c]) if c in got else '-':33}" for c in COLUMNS)
            print(f"{name:8} | {cells} | {m[1]} / {m[0]}, {BEST[name]}", flush=True)
            for col, label in (("random", "random"), ("lines", "two lines")):
                if args.waits and col in got:
                    print(f"  {label}:\n{why_slow(got[col])}", flush=True)
        if "3.4" in tables:
            print("\nTable 3.4, Cross, 10 robots: ours (formed%, mean s, min s, distance m, "
                  "redundant) | thesis (distance m, mean s, min s)")  # fmt: skip
            for place, ref in SEED_PLACES.items():
                cfg = dataclasses.replace(base, robots=10, seed_at=place)
                b = batch(pool, "cross", cfg, seeds)
                print(f"{place:12} | {fmt(b):33} | {ref[0]} / {ref[1]} / {ref[2]}", flush=True)
                if args.waits:
                    print(why_slow(b), flush=True)
    print(f"\n{time.perf_counter() - t0:.0f} s wall")


if __name__ == "__main__":
    main()
