"""Sweep throughput: runs per minute on 1 and 2 worker processes (spawned), for a sweep of
short A* plans (overhead-bound: process start, imports, one fsynced row per run) and one of
DAM runs (compute-bound: 10 robots, the thesis' controller, up to 400 s simulated).

Run: python benchmarks/sweep.py [--dam-seeds 8] [--astar-seeds 40]
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from shapec.experiments.spec import expand  # noqa: E402
from shapec.experiments.spec_file import parse_spec  # noqa: E402
from shapec.experiments.sweep import run_sweep  # noqa: E402

ASTAR = """
name = "bench-astar"
organisms = ["snake", "tshape"]
seeds = {seeds}
[[algorithms]]
name = "astar"
options = {{ planner = "scalable" }}
[[placements]]
start = "random"
"""

DAM = """
name = "bench-dam"
organisms = ["snake"]
robots = [10]
seeds = {seeds}
[[algorithms]]
name = "dam"
options = {{ approach = "pcontrol", timeout = 400 }}
[[placements]]
start = "random"
"""


def measure(text: str, workers: int) -> tuple[int, float, dict[str, int]]:
    spec = parse_spec(text, ROOT / "bench.toml")
    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        summary = run_sweep(spec, Path(tmp) / "s", workers=workers)
        wall = time.perf_counter() - t0
    return len(expand(spec)), wall, summary.counts


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--dam-seeds", type=int, default=24)
    ap.add_argument("--astar-seeds", type=int, default=40)
    args = ap.parse_args()
    print(f"{'sweep':12s} {'workers':>7s} {'runs':>5s} {'wall [s]':>9s} {'runs/min':>9s}  statuses")
    for name, text in (("astar", ASTAR.format(seeds=args.astar_seeds)),
                       ("dam", DAM.format(seeds=args.dam_seeds))):  # fmt: skip
        base = None
        for workers in (1, 2):
            n, wall, counts = measure(text, workers)
            rpm = 60.0 * n / wall
            base = base or rpm
            print(f"{name:12s} {workers:7d} {n:5d} {wall:9.2f} {rpm:9.1f}  {counts}"
                  + (f"  (x{rpm / base:.2f})" if workers > 1 else ""))  # fmt: skip


if __name__ == "__main__":
    main()
