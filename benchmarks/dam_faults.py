"""The DAM former when the world is not kind (issue 7): faults, obstacles, lock avoidance.

Three tables, each cell ``--seeds`` seeded runs (default 40) at rule Five (5 x modules, random
start, seed in the middle, 400 s limit) on Cross and Hshape:

1. every fault at three levels (message loss on both channels, locked wheels, sensor noise,
   slipping wheels, docking imprecision): formed within 400 s, mean formation time of the formed
   runs, redundant recruits, infeasible runs;
2. random obstacle fields of 0, 5, 10 and 20% density with ascending-ID and priority lock
   avoidance;
3. ascending-ID against priority lock avoidance with the thesis' controller (``pcontrol``, where
   the recruitment locks of Fig. 3.3 happen), 10 robots and rule Five: redundant recruits and
   how much priority cuts them.

Targets: at 20% message loss and with one locked robot at least 90% of runs form within 400 s;
priority lock avoidance cuts redundant recruits against ascending-ID order.

    python benchmarks/dam_faults.py [--seeds 40] [--jobs 2] [--tables 1,2,3]
        [--faults none,noise] [--param NAME=VALUE]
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
from shapec.formers.dam.faults import parse_faults
from shapec.formers.dam.harness import run_dam
from shapec.formers.dam.validate import validate

EXAMPLES = Path(__file__).resolve().parent.parent / "examples"
SHAPES = ("cross", "hshape")
LIMIT = 400.0

#: (group, label, --fault items): three levels per fault, as the dam-faults sweep preset.
FAULTS: list[tuple[str, str, list[str]]] = [
    ("none", "no faults", []),
    ("loss", "loss 5%", ["loss=0.05"]),
    ("loss", "loss 20%", ["loss=0.2"]),
    ("loss", "loss 50%", ["loss=0.5"]),
    ("lock", "1 locked", ["lock=1"]),
    ("lock", "3 locked", ["lock=3"]),
    ("lock", "6 locked", ["lock=6"]),
    ("noise", "noise 0.02/1deg", ["range_noise=0.02", "bearing_noise=1"]),
    ("noise", "noise 0.05/3deg", ["range_noise=0.05", "bearing_noise=3"]),
    ("noise", "noise 0.1/6deg", ["range_noise=0.1", "bearing_noise=6"]),
    ("slip", "5 slipping", ["slip=5"]),
    ("slip", "15 slipping", ["slip=15"]),
    ("slip", "all slip 0.3-1", ["slip=1000", "slip_min=0.3"]),
    ("dock", "dock err 0.03", ["dock_error=0.03"]),
    ("dock", "dock err 0.06", ["dock_error=0.06"]),
    ("dock", "dock err 0.1", ["dock_error=0.1"]),
]
DENSITIES = (0.0, 0.05, 0.1, 0.2)


def one(job: tuple[str, DamConfig, list[str], int]) -> tuple[str, float, int, bool]:
    name, cfg, faults, seed = job
    r = run_dam(compile_file(EXAMPLES / f"{name}.org"), cfg, seed, faults=parse_faults(faults))
    return r.status, r.sim_time, int(r.organism_stats["redundant_recruits"]), validate(r).valid


def batch(pool, name: str, cfg: DamConfig, faults: list[str], seeds: int) -> dict[str, float]:
    rows = list(pool.map(one, [(name, cfg, faults, s) for s in range(seeds)]))
    formed = [r for r in rows if r[0] == "formed" and r[1] <= LIMIT]
    return {
        "rate": len(formed) / len(rows),
        "mean": statistics.mean(r[1] for r in formed) if formed else float("nan"),
        "red": statistics.mean(r[2] for r in rows),
        "infeasible": sum(r[0] == "infeasible" for r in rows),
        "invalid": sum(not r[3] for r in rows),
    }


def cell(s: dict[str, float]) -> str:
    extra = f", {s['infeasible']} inf." if s["infeasible"] else ""
    bad = f", {s['invalid']} INVALID" if s["invalid"] else ""
    return f"{100 * s['rate']:.0f}%, {s['mean']:.0f} s, {s['red']:.2f} red.{extra}{bad}"


def fault_table(
    pool, base: DamConfig, seeds: int, groups: set[str]
) -> dict[tuple[str, str], dict[str, float]]:
    print(f"\n## Faults (rule Five, {seeds} seeds: formed within {LIMIT:.0f} s, mean time of "
          "the formed runs, redundant recruits, infeasible runs)\n")  # fmt: skip
    print("| fault | " + " | ".join(SHAPES) + " |")
    print("| --- | " + " | ".join("---" for _ in SHAPES) + " |")
    out = {}
    for group, label, faults in FAULTS:
        if group not in groups:
            continue
        row = []
        for shape in SHAPES:
            s = batch(pool, shape, base, faults, seeds)
            out[(label, shape)] = s
            row.append(cell(s))
        print(f"| {label} | " + " | ".join(row) + " |", flush=True)
    return out


def obstacle_table(pool, base: DamConfig, seeds: int) -> None:
    print(f"\n## Random obstacle fields (rule Five, {seeds} seeds)\n")
    heads = [f"{shape} {lock}" for shape in SHAPES for lock in ("id", "priority")]
    print("| density | " + " | ".join(heads) + " |")
    print("| --- | " + " | ".join("---" for _ in heads) + " |")
    for density in DENSITIES:
        row = []
        for shape in SHAPES:
            for lock in ("id", "priority"):
                cfg = dataclasses.replace(base, obstacle_density=density, lock_avoidance=lock)
                row.append(cell(batch(pool, shape, cfg, [], seeds)))
        print(f"| {100 * density:.0f}% | " + " | ".join(row) + " |", flush=True)


def priority_table(pool, base: DamConfig, seeds: int) -> None:
    print(f"\n## Lock avoidance, thesis controller (pcontrol), {seeds} seeds: redundant recruits\n")
    print("| shape | robots | id order | priority | change | formed id / priority |")
    print("| --- | --- | --- | --- | --- | --- |")
    for shape in SHAPES:
        for robots in (10, 0):
            got = {}
            for lock in ("id", "priority"):
                cfg = dataclasses.replace(base, approach="pcontrol", robots=robots,
                                          lock_avoidance=lock)  # fmt: skip
                got[lock] = batch(pool, shape, cfg, [], seeds)
            a, b = got["id"]["red"], got["priority"]["red"]
            change = f"{100 * (b - a) / a:+.0f}%" if a > 0 else "n/a"
            label = "rule Five" if robots == 0 else str(robots)
            print(f"| {shape} | {label} | {a:.2f} | {b:.2f} | {change} | "
                  f"{100 * got['id']['rate']:.0f}% / {100 * got['priority']['rate']:.0f}% |",
                  flush=True)  # fmt: skip


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=40)
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--tables", default="1,2,3", help="which tables: 1 faults, 2 obstacles, 3 "
                    "lock avoidance")  # fmt: skip
    ap.add_argument("--param", action="append", default=[], help="NAME=VALUE for DamConfig")
    ap.add_argument("--faults", default=",".join(dict.fromkeys(g for g, _, _ in FAULTS)),
                    help="table 1's rows: fault groups, comma-separated")  # fmt: skip
    args = ap.parse_args()
    base = apply_params(dataclasses.replace(DamConfig(), timeout=LIMIT), args.param)
    tables = {t.strip() for t in args.tables.split(",")}
    groups = {g.strip() for g in args.faults.split(",")}
    if unknown := groups - {g for g, _, _ in FAULTS}:
        ap.error(f"--faults: unknown group {', '.join(sorted(unknown))}")
    t0 = time.perf_counter()
    with ProcessPoolExecutor(max_workers=args.jobs) as pool:
        if "1" in tables:
            res = fault_table(pool, base, args.seeds, groups)
            targets = [label for label in ("loss 20%", "1 locked") if (label, SHAPES[0]) in res]
            if targets:
                print("\nTargets (>= 90% formed within 400 s):")
            for label in targets:
                for shape in SHAPES:
                    rate = res[(label, shape)]["rate"]
                    verdict = "ok" if rate >= 0.9 else "MISSED"
                    print(f"  {label}, {shape}: {100 * rate:.0f}% {verdict}")
        if "2" in tables:
            obstacle_table(pool, base, args.seeds)
        if "3" in tables:
            priority_table(pool, base, args.seeds)
    print(f"\n{time.perf_counter() - t0:.0f} s wall")


if __name__ == "__main__":
    main()
