"""Where Flocking robots are, and how long a beacon waits for one, with the seed near the walls.

Cross with 10 robots (Table 3.4's setting) with the seed in the centre and at the thesis' four
places near the walls; from each run's trace (sampled every 0.2 s): the Flocking robots' share
of time within 3 sizes of an arena wall, their density within the beacon range of the seed
relative to the arena's mean density, and the mean wait of a beacon (from a docking, when the
token moves on, to the next robot in LocateBeacon), over all beacons and over the beacons whose
goal lies within 5 sizes of a wall. ``--param`` changes the config (e.g. the former Flocking:
``--param flock_turn=1.2 --param wall_follow=0 --param arena_base=46``).

    python benchmarks/dam_walls.py [--seeds 10] [--first-seed 0] [--jobs 2] [--param N=V]
"""

from __future__ import annotations

import argparse
import math
import statistics
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

from shapec.compiler.load import compile_file
from shapec.formers.dam.config import DamConfig, apply_params
from shapec.formers.dam.harness import run_dam

CROSS = Path(__file__).resolve().parent.parent / "examples" / "cross.org"
PLACES = ("center", "right", "left", "right-bottom", "left-top")
BY_WALL = 3.0  # a Flocking robot this close to a wall counts as "by the walls" [sizes]
WALL_GOAL = 5.0  # a beacon whose goal is this close to a wall counts as "by the wall"


def one(job: tuple[DamConfig, int]) -> dict[str, float | list[float] | str]:
    cfg, seed = job
    r = run_dam(compile_file(CROSS), cfg, seed)
    tr = r.trace
    w, h = tr.arena
    flock = tr.states == tr.state_names.index("Flocking")
    busy = [tr.state_names.index(s) for s in ("LocateBeacon", "Alignment", "Docking")]
    recruiting = np.isin(tr.states, busy).any(axis=1)
    x, y = tr.poses[:, :, 0][flock], tr.poses[:, :, 1][flock]
    wall = np.minimum(np.minimum(x, w - x), np.minimum(y, h - y))
    sx, sy, _ = r.seed_pose
    near = np.hypot(x - sx, y - sy) <= cfg.recruit_range
    # The disc around the seed clipped to the arena, by sampling its area on a grid.
    gx, gy = np.meshgrid(np.arange(0.25, w, 0.5), np.arange(0.25, h, 0.5))
    disc = float(np.mean(np.hypot(gx - sx, gy - sy) <= cfg.recruit_range))
    # Sequential recruitment: after each docking the next beacon is on; it waits until a
    # robot is recruited (the recruit target is where that beacon's goal is).
    waits, wall_waits = [], []
    docked = tr.series["modules_docked"]
    t0: float | None = 0.0
    idle = True  # no recruit on its way since t0 (the one that just docked may still show)
    for k in range(1, len(tr.times)):
        if docked[k] > docked[k - 1]:
            t0, idle = float(tr.times[k]), False
        idle = idle or not recruiting[k]
        if t0 is not None and idle and recruiting[k]:
            waits.append(float(tr.times[k]) - t0)
            q = tr.recruit_target[k]
            if not np.isnan(q[0]) and min(q[0], w - q[0], q[1], h - q[1]) <= WALL_GOAL:
                wall_waits.append(waits[-1])
            t0 = None
    return {
        "status": r.status,
        "time": r.sim_time,
        "by_wall": float(np.mean(wall <= BY_WALL)) if len(wall) else math.nan,
        "near_density": float(np.mean(near)) / disc if len(x) else math.nan,
        "waits": waits,
        "wall_waits": wall_waits,
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=10)
    ap.add_argument("--first-seed", type=int, default=0)
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--places", nargs="+", default=list(PLACES))
    ap.add_argument("--param", action="append", default=[])
    args = ap.parse_args()
    base = apply_params(DamConfig(robots=10, recruit="sequential"), args.param)
    seeds = range(args.first_seed, args.first_seed + args.seeds)
    print(f"Cross, 10 robots, seeds {seeds.start}-{seeds.stop - 1}, arena "
          f"{base.arena_for(10)[0]:g}, flock_turn {base.flock_turn:g}, wall_follow "
          f"{base.wall_follow:g}")  # fmt: skip
    print(f"{'place':12} {'formed':>7} {'mean s':>7} {'by walls':>8} {'near seed':>9} "
          f"{'wait s':>7} {'wall-beacon wait s':>18}")  # fmt: skip
    with ProcessPoolExecutor(args.jobs) as pool:
        for place in args.places:
            cfg = apply_params(base, [f"seed_at={place}"])
            rows = list(pool.map(one, [(cfg, s) for s in seeds]))
            formed = sum(r["status"] == "formed" for r in rows)
            waits = [x for r in rows for x in r["waits"]]
            wall_waits = [x for r in rows for x in r["wall_waits"]]
            ww = f"{statistics.mean(wall_waits):7.1f} ({len(wall_waits)})" if wall_waits else "-"
            print(f"{place:12} {formed:>3}/{len(rows):<3} "
                  f"{statistics.mean(r['time'] for r in rows):7.1f} "
                  f"{100 * statistics.mean(r['by_wall'] for r in rows):7.0f}% "
                  f"{statistics.mean(r['near_density'] for r in rows):9.2f} "
                  f"{statistics.mean(waits):7.1f} {ww:>18}", flush=True)  # fmt: skip


if __name__ == "__main__":
    main()
