"""Deadlines: how far past its deadline each A* planner returns, on instances too big to finish.

Run: python benchmarks/astar_deadlines.py [--limits 0.001,0.1,1]

Instances: 1,000 robots on 64 x 64 with 10% obstacles (dense block goals, anonymous; random
goals, labelled) and the joint A* on 200 robots (its first expansion alone takes seconds).
Target (issue 12): every planner returns within 10% + 0.2 s of its limit, with its best valid
plan or none (a returned plan is re-checked by the validator here).
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "benchmarks"))

from astar_scale import instance, labelled_instance  # noqa: E402

from shapec.formers.astar import joint, lacam, pibt, scalable  # noqa: E402
from shapec.formers.astar.validate import validate_plan  # noqa: E402


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--limits", default="0.001,0.1,1")
    args = ap.parse_args()
    anon = instance(1000, 0.1, "block", 0)
    lab = labelled_instance(1000, 0)
    small = instance(200, 0.1, "block", 0)
    cases = [
        ("scalable", anon, lambda p, d: scalable.plan(p, deadline=d)),
        ("lacam", lab, lambda p, d: lacam.plan(p, deadline=d, rng=np.random.default_rng(0))),
        ("pibt", lab, lambda p, d: pibt.plan(p, deadline=d, rng=np.random.default_rng(0))),
        ("joint", small, lambda p, d: joint.plan(p, deadline=d)),
    ]
    print(f"{'planner':>9} {'limit s':>8} {'returned s':>10} {'over s':>7} {'status':>8} plan")
    worst = 0.0
    for name, p, run in cases:
        for limit in (float(v) for v in args.limits.split(",")):
            t0 = time.perf_counter()
            r = run(p, t0 + limit)
            took = time.perf_counter() - t0
            ok = "-"
            if r.paths is not None:
                ok = "valid" if validate_plan(p.grid, p.starts, p.goals, r.paths,
                                              sequential=r.sequential,
                                              labelled=p.labelled) else "INVALID"  # fmt: skip
            over = took - limit
            if r.status.value == "TIMEOUT":
                worst = max(worst, over - 0.1 * limit)
            print(f"{name:>9} {limit:>8.3f} {took:>10.3f} {over:>7.3f} {r.status.value:>8} {ok}",
                  flush=True)  # fmt: skip
    print(f"\nworst overshoot beyond 10% of the limit: {worst:.3f} s (target <= 0.2)")


if __name__ == "__main__":
    main()
