"""The recruits' lattice queries of one DAM run, replayed through the planner's Python and its
compiled kernel: how often a recruit plans, how often the answer changes, and what a query costs.

One seeded run (the defaults; ``--organism`` as ``benchmarks/dam_scale.py`` knows them, gear by
default) to ``--timeout`` simulated seconds records every ``LatticePlanner.solve`` call (its
inputs and outcome) and which recruit made it. It prints the queries per recruit per second of
recruitment, how many of a recruit's queries answered as its previous one did (by outcome), and
then the CPU seconds of replaying every query through ``LatticePlanner(compiled=False)`` (the
Python reference) and the compiled query (``shapec.sim.lattice_kernels``), best of two rounds
each in this one process, with the count of replayed outcomes that differ from the run's (the
path, pre-dock point, status, expansions and leak flag must all be equal: 0 expected).

    python benchmarks/lattice_queries.py [--organism gear] [--timeout 300] [--seed 0]
"""

from __future__ import annotations

import argparse
import dataclasses
import time
from collections import Counter
from typing import Any

import numpy as np
from dam_scale import organism

from shapec.formers.dam.config import DamConfig
from shapec.formers.dam.harness import Harness
from shapec.formers.dam.planned import PlannedApproach
from shapec.formers.dam.recruiting import Recruiting
from shapec.sim.footprint import ApproachPlan
from shapec.sim.lattice_approach import LatticePlanner


def _same(a: ApproachPlan, b: ApproachPlan) -> bool:
    paths = (a.path is None) == (b.path is None) and (
        a.path is None or (a.path.shape == b.path.shape and bool(np.all(a.path == b.path)))  # type: ignore[union-attr]
    )
    return paths and (a.status, a.predock, a.effort, a.leaked) == (
        b.status, b.predock, b.effort, b.leaked
    )  # fmt: skip


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--organism", default="gear")
    ap.add_argument("--timeout", type=float, default=300.0)
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()
    queries: list[tuple[Any, ...]] = []
    who: list[int | None] = [None]
    recruit_ticks = Counter[int]()
    solve, plan, tick = LatticePlanner.solve, PlannedApproach._plan, Recruiting._tick_recruit

    def solve_kept(self: LatticePlanner, start: Any, goal: Any, **kw: Any) -> ApproachPlan:
        cells = np.array(kw.get("blocked_cells", ()), dtype=float).reshape(-1, 2)
        robots = kw.get("robots")
        q = solve(self, start, goal, **kw)
        kept = dataclasses.replace(q, path=None if q.path is None else q.path.copy())
        sensed = None if robots is None else robots.copy()
        queries.append((who[0], start, goal, cells, sensed, kept))
        return q

    def plan_of(self: PlannedApproach, *a: Any) -> Any:
        who[0] = self.robot  # type: ignore[attr-defined]
        return plan(self, *a)

    def tick_counted(self: Recruiting, i: int, *a: Any) -> None:
        recruit_ticks[i] += 1
        tick(self, i, *a)

    LatticePlanner.solve = solve_kept  # type: ignore[method-assign,assignment]
    PlannedApproach._plan = plan_of  # type: ignore[method-assign]
    Recruiting._tick_recruit = tick_counted  # type: ignore[method-assign]
    cfg = dataclasses.replace(DamConfig(), timeout=args.timeout)
    try:
        h = Harness(organism(args.organism), cfg, args.seed)
        result = h.run()
    finally:
        LatticePlanner.solve = solve  # type: ignore[method-assign]
        PlannedApproach._plan = plan  # type: ignore[method-assign]
        Recruiting._tick_recruit = tick  # type: ignore[method-assign]
    recruit_s = sum(recruit_ticks.values()) * cfg.control_period
    print(f"{args.organism}, seed {args.seed}, {h.n} robots, {result.sim_time:.0f} s simulated: "
          f"{len(queries)} lattice queries by {len({q[0] for q in queries})} recruits, "
          f"{len(queries) / max(recruit_s, 1e-9):.2f} a recruit a second of recruitment "
          f"({recruit_s:.0f} recruit-seconds)")  # fmt: skip
    last: dict[int | None, ApproachPlan] = {}
    again = Counter[str]()
    for q in queries:
        prev = last.get(q[0])
        if prev is not None:
            same = _same(dataclasses.replace(q[5], effort=0, leaked=False),
                         dataclasses.replace(prev, effort=0, leaked=False))  # fmt: skip
            again[f"{q[5].status.name} {'as before' if same else 'changed'}"] += 1
        last[q[0]] = q[5]
    print("a recruit's query against its previous one:",
          ", ".join(f"{k} {v}" for k, v in sorted(again.items())))  # fmt: skip
    best: dict[str, float] = {}
    for _ in range(2):
        for name, compiled in (("python", False), ("compiled", True)):
            planner = LatticePlanner(h.width, h.height, compiled=compiled)
            t0 = time.process_time()
            differ = sum(
                not _same(planner.solve(s, g, blocked_cells=c, robots=r), q)
                for _, s, g, c, r, q in queries
            )
            spent = time.process_time() - t0
            best[name] = min(best.get(name, spent), spent)
            print(f"  {name:<9} {spent:6.3f} s CPU, {differ} outcomes differ", flush=True)
    print(f"replay, best of 2: Python {best['python']:.3f} s, compiled {best['compiled']:.3f} s "
          f"({best['python'] / max(best['compiled'], 1e-9):.1f}x)")  # fmt: skip


if __name__ == "__main__":
    main()
