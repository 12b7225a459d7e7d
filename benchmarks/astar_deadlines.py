"""Deadlines: how far past its limit each A* planner's run returns, the validator included.

Run: python benchmarks/astar_deadlines.py [--limits 0.001,0.1,0.3,1,3,10]
     python benchmarks/astar_deadlines.py --big --limits 3,30   (10,000 agents on 256 x 256)

Each run is ``former.solve`` as the CLI calls it: the planner, then the independent validator
and the plan's statistics, all within ``--limits`` seconds. Instances: 1,000 agents on 64 x 64
with 10% obstacles (anonymous: a dense block of goals, ``scalable``; labelled: uniform random
goals for ``lacam`` and ``pibt``, and the dense block's cells as labelled goals for
``lacam-block``, whose run goes through the reversed plan, the inside-out rounds and the LNS),
and the joint A* on 200 robots (its first expansion alone takes seconds); ``--big``: 10,000
agents on 256 x 256 + 10%, labelled uniform goals (``lacam``) and the anonymous dense block
(``scalable``). "phase" is the last phase a progress report named before the run returned,
"silent" the longest gap between two reports (or from the start to the first). Target
(issue 23): every run returns within 0.2 s of its limit, under load; a returned plan is valid.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "benchmarks"))

from astar_scale import big_instance, instance, labelled_instance  # noqa: E402

import shapec.formers.astar.lacam  # noqa: E402, F401  (compiled kernels load before any clock)
from shapec.formers.astar.former import solve  # noqa: E402
from shapec.formers.astar.options import AstarOptions  # noqa: E402
from shapec.formers.astar.problem import GridProblem  # noqa: E402
from shapec.formers.base import Progress  # noqa: E402


def cases(big: bool) -> list[tuple[str, str, GridProblem]]:
    """(label, planner, problem) of every run."""
    if big:
        return [("lacam", "lacam", big_instance("uniform", 10_000, 256, 0)),
                ("scalable", "scalable", big_instance("anonymous", 10_000, 256, 0))]  # fmt: skip
    lab = labelled_instance(1000, 0)
    return [
        ("scalable", "scalable", instance(1000, 0.1, "block", 0)),
        ("lacam", "lacam", lab),
        ("lacam-block", "lacam", labelled_instance(1000, 0, "block")),
        ("pibt", "pibt", lab),
        ("joint", "joint", instance(200, 0.1, "block", 0)),
    ]


def run(planner: str, p: GridProblem, limit: float) -> tuple[float, Any, str, float]:
    """One ``solve``: seconds it took, its summary, the last phase reported, longest silence."""
    seen: dict[str, Any] = {"phase": "-", "last": 0.0, "silent": 0.0}

    def progress(report: Progress) -> None:
        now = report.done
        seen["silent"] = max(seen["silent"], now - seen["last"])
        seen["last"] = now
        seen["phase"] = str(report.fields.get("phase", seen["phase"]))

    t0 = time.perf_counter()
    _, summary, _ = solve(p, AstarOptions(planner=planner, timeout=limit), t0 + limit,
                          np.random.default_rng(0), progress)  # fmt: skip
    took = time.perf_counter() - t0
    seen["silent"] = max(seen["silent"], took - seen["last"])
    return took, summary, seen["phase"], seen["silent"]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--limits", default="0.001,0.1,0.3,1,3,10")
    ap.add_argument("--big", action="store_true", help="10,000 agents on 256 x 256")
    args = ap.parse_args()
    limits = [float(v) for v in args.limits.split(",")]
    print(f"{'planner':>11} {'limit s':>8} {'returned s':>10} {'over s':>7} {'status':>8} "
          f"{'plan':>7} {'silent s':>8} phase")  # fmt: skip
    worst, worst_silent = -1e9, 0.0
    for label, planner, p in cases(args.big):
        for limit in limits:
            took, summary, phase, silent = run(planner, p, limit)
            plan = {None: "-", True: "valid", False: "INVALID"}[summary["valid"]]
            over = took - limit
            worst, worst_silent = max(worst, over), max(worst_silent, silent)
            print(f"{label:>11} {limit:>8.3f} {took:>10.3f} {over:>7.3f} {summary['status']:>8} "
                  f"{plan:>7} {silent:>8.2f} {phase}", flush=True)  # fmt: skip
    print(f"\nworst overshoot: {worst:.3f} s (target <= 0.2); longest silence {worst_silent:.2f} s")


if __name__ == "__main__":
    main()
