"""The scalable and labelled planners at scale: the issue-12 target table, and a size sweep.

Run: python benchmarks/astar_scale.py [--seeds 5] [--held-out 2] [--only labelled]  (targets)
     python benchmarks/astar_scale.py --big uniform,10000,256 --timeout 120   (one large case)
     python benchmarks/astar_scale.py --step-time 1000          (one compiled PIBT step)
     python benchmarks/astar_scale.py --node-rate 1000 --timeout 30   (LaCAM's search rate)
     python benchmarks/astar_scale.py --node-rate 1000 --cpu-budget 10 --timeout 120
                                                  (its visits in 10 s of one core)
     python benchmarks/astar_scale.py --sweep [--sizes 10,100,1000] [--seeds 3]

Instances (seeded generators, as issue 12 asks): a square map of side max(10, ceil(2 sqrt(N)))
(100 robots get 20 x 20, 1,000 get 64 x 64), empty or with 10% obstacles drawn with
``shapec.maps.random_map`` (free space kept connected; goal cells kept free); N starts drawn
uniformly from the free cells; the goal is a dense block (a square of N cells in the middle)
or an organism (a comb: a spine with teeth). Labelled instances: the same maps, N random
starts and N random goals, each agent its own. Seeds 0 .. seeds-1 are the ones we tuned on;
the next ``--held-out`` seeds were not looked at while tuning (marked ``held-out``). Every plan
is re-checked by the validator. Times are wall seconds on a shared machine, with the CPU
seconds beside them.

Targets (issue 12): anonymous, 1,000 robots, 64 x 64 + 10%: makespan <= optimum + 1, sum of
costs <= 1.02 x the true-distance bound, <= 10 s on one core; 100 robots in a dense block on
20 x 20: at the bounds, < 1 s. Issue 23 (labelled, ``--lab-timeout`` 10 s): 1,000 agents with
dense-block goals (the block's cells dealt to random starts) solved 5/5 at <= 3.0 x the bound;
uniform random goals <= 1.30 x; ``--big``: 3,600 and 10,000 agents on 256 x 256 + 10%,
labelled random goals and anonymous dense block, valid within 120 s under 4 GB (``--big`` runs
one instance in its own process so the peak memory printed is that run's).
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

try:
    import resource  # Unix only: the peak memory of ``--cpu-budget`` runs
except ImportError:
    resource = None

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from shapec.formers.astar import scalable  # noqa: E402
from shapec.formers.astar.measures import path_stats  # noqa: E402
from shapec.formers.astar.problem import (  # noqa: E402
    GridProblem,
    PlanResult,
    cost_matrix,
    goal_distances,
    lower_bounds,
    random_starts,
)
from shapec.formers.astar.validate import validate_plan  # noqa: E402
from shapec.lattice import Cell  # noqa: E402
from shapec.maps import GridMap, random_map  # noqa: E402


def side_for(n: int) -> int:
    return max(10, math.ceil(2 * math.sqrt(n)))


def dense_block(n: int, side: int) -> list[Cell]:
    k = math.ceil(math.sqrt(n))
    x0 = y0 = (side - k) // 2
    return [(x0 + i % k, y0 + i // k) for i in range(n)]


def comb(n: int, side: int) -> list[Cell]:
    """A spine along a row with teeth hanging down every other column: a lattice tree."""
    width = side - 4
    teeth = math.ceil(width / 2)
    length = max(1, math.ceil((n - width) / teeth))
    y0 = max(1, (side - length - 1) // 2)
    cells = [(2 + i, y0) for i in range(width)]
    for d in range(1, length + 1):
        cells += [(2 + 2 * t, y0 + d) for t in range(teeth)]
    if len(cells) < n:
        raise SystemExit(f"comb of {n} does not fit a {side} map")
    return cells[:n]


def instance(n: int, obstacles: float, goal: str, seed: int) -> GridProblem:
    rng = np.random.default_rng(seed)
    side = side_for(n)
    goals = dense_block(n, side) if goal == "block" else comb(n, side)
    grid = GridMap.empty(side, side)
    if obstacles > 0:
        grid = random_map(side, side, obstacles, rng)
        blocked = grid.blocked.copy()
        for x, y in goals:  # freeing cells cannot disconnect the free space
            blocked[y, x] = False
        grid = GridMap(blocked, grid.name)
    return GridProblem(grid, tuple(random_starts(n, grid, rng)), tuple(goals))


def labelled_instance(n: int, seed: int, goal: str = "uniform") -> GridProblem:
    """N agents on the 10%-obstacle map of ``instance``, random distinct starts; goals drawn
    uniformly (``uniform``) or the dense block, in the block's row order (``block``)."""
    base = instance(n, 0.1, "block", seed)
    if goal == "block":
        return GridProblem(base.grid, base.starts, base.goals, labelled=True)
    rng = np.random.default_rng(10_000 + seed)
    goals = random_starts(n, base.grid, rng)
    return GridProblem(base.grid, base.starts, tuple(goals), labelled=True)


def big_instance(kind: str, n: int, side: int, seed: int) -> GridProblem:
    """N agents on a side x side map with 10% obstacles (the dense block's cells kept free):
    ``uniform`` labelled goals, ``block`` labelled dense-block goals, ``anonymous`` block."""
    rng = np.random.default_rng(seed)
    goals = dense_block(n, side)
    blocked = random_map(side, side, 0.1, rng).blocked.copy()
    for x, y in goals:
        blocked[y, x] = False
    grid = GridMap(blocked, f"random-{side}-{side}-10")
    starts = tuple(random_starts(n, grid, rng))
    if kind == "uniform":
        goals = random_starts(n, grid, np.random.default_rng(10_000 + seed))
    return GridProblem(grid, starts, tuple(goals), labelled=kind != "anonymous")


def optimum_makespan(p: GridProblem, lower: int) -> int:
    """The least horizon with a feasible time-expanded flow (independent of the planner)."""
    from shapec.formers.astar.flow import FlowPlanner

    fp = FlowPlanner(p)
    t = lower
    while not fp.network(t).feasible():
        t += 1
    return t


def targets(seeds: int, held_out: int, timeout: float, lab_timeout: float, only: str,
            goals: tuple[str, ...] = ("block", "uniform")) -> None:  # fmt: skip
    from shapec.formers.astar.bounds import bounds

    if only != "labelled":
        anonymous_targets(seeds, held_out, timeout, bounds)
    if only != "anonymous":
        labelled_targets(seeds, held_out, lab_timeout, goals)


def anonymous_targets(seeds: int, held_out: int, timeout: float, bounds: Callable) -> None:

    print("== anonymous (scalable), 1,000 robots, 64x64 + 10% obstacles, dense block goal")
    print(f"{'seed':>4} {'':>8} {'wall s':>7} {'cpu s':>6} {'makespan':>8} {'opt':>4} {'LB':>4} "
          f"{'SoC':>7} {'LB':>7} {'SoC/LB':>7} {'method':>6} valid")  # fmt: skip
    rows = []
    for seed in range(seeds + held_out):
        p = instance(1000, 0.1, "block", seed)
        t0, c0 = time.perf_counter(), time.process_time()
        r = scalable.plan(p, deadline=t0 + timeout)
        wall, cpu = time.perf_counter() - t0, time.process_time() - c0
        b = bounds(p)
        opt = optimum_makespan(p, b.makespan)
        ok = r.paths is not None and bool(validate_plan(p.grid, p.starts, p.goals, r.paths))
        s = path_stats(r.paths, sequential=False) if r.paths is not None else None
        tag = "held-out" if seed >= seeds else ""
        mk = s["makespan"] if s else None
        soc = s["sum_of_costs"] if s else None
        ratio = soc / b.soc if soc else float("nan")
        rows.append((wall, cpu, mk, opt, ratio, ok))
        print(f"{seed:>4} {tag:>8} {wall:>7.2f} {cpu:>6.2f} {mk!s:>8} {opt:>4} {b.makespan:>4} "
              f"{soc!s:>7} {b.soc:>7} {ratio:>7.4f} {r.message[:6]:>6} {'yes' if ok else 'NO'}",
              flush=True)  # fmt: skip
    print(f"  worst: wall {max(r[0] for r in rows):.2f} s, cpu {max(r[1] for r in rows):.2f} s "
          f"(<= 10), makespan - optimum {max((r[2] or 10**9) - r[3] for r in rows)} (<= 1), "
          f"SoC/LB {max(r[4] for r in rows):.4f} (<= 1.02), all valid: {all(r[5] for r in rows)}")

    print("\n== anonymous, 100 robots, 20x20 empty, dense block goal")
    worst = (0.0, 0, 0)
    for seed in range(seeds + held_out):
        p = instance(100, 0.0, "block", seed)
        t0 = time.perf_counter()
        r = scalable.plan(p, deadline=t0 + timeout)
        wall = time.perf_counter() - t0
        b = bounds(p)
        s = path_stats(r.paths, sequential=False)
        assert validate_plan(p.grid, p.starts, p.goals, r.paths)
        worst = (max(worst[0], wall), max(worst[1], s["makespan"] - b.makespan),
                 max(worst[2], s["sum_of_costs"] - b.soc))  # fmt: skip
        print(f"  seed {seed}: {wall:.3f} s, makespan {s['makespan']} ({b.makespan}), sum of "
              f"costs {s['sum_of_costs']} ({b.soc}), {r.message}", flush=True)
    print(f"  worst: {worst[0]:.3f} s (< 1), makespan - bound {worst[1]}, SoC - bound {worst[2]}"
          " (0 = at the bounds)")



def labelled_targets(seeds: int, held_out: int, timeout: float, goals: tuple[str, ...]) -> None:
    lab_head()
    for goal in goals:
        print(f"\n== labelled (lacam), 1,000 agents, 64x64 + 10% obstacles, {goal} goals, "
              f"--timeout {timeout:g}")
        print(LAB_HEAD)
        rows = [lab_row(labelled_instance(1000, seed, goal), timeout, seed, seed >= seeds)
                for seed in range(seeds + held_out)]
        lab_summary(rows)


LAB_HEAD = (f"{'seed':>4} {'':>8} {'wall s':>7} {'cpu s':>6} {'first s':>7} {'1st/LB':>7} "
            f"{'SoC/LB':>7} {'makespan':>8} {'LB':>4} {'nodes':>7} valid")  # fmt: skip


def lab_head() -> None:
    print("\nlabelled rows: first = LaCAM's first plan (s, sum of costs / bound), SoC/LB = the "
          "final plan after LaCAM* and the LNS;\nthe bound is the sum of each agent's own "
          "distance.")


def lab_row(p: GridProblem, timeout: float, seed: int, held: bool) -> dict:
    """Plan one labelled instance with LaCAM* to the deadline; print and return its row."""
    from shapec.formers.astar import lacam
    from shapec.formers.astar.bounds import bounds

    t0, c0 = time.perf_counter(), time.process_time()
    r = lacam.plan(p, deadline=t0 + timeout, rng=np.random.default_rng(seed))
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    b = bounds(p, r.distances)
    ok = r.paths is not None and bool(
        validate_plan(p.grid, p.starts, p.goals, r.paths, labelled=True)
    )
    s = path_stats(r.paths, sequential=False) if r.paths is not None else None
    ratio = s["sum_of_costs"] / b.soc if s and b.soc else float("nan")
    first = (r.first_sum_of_costs or 0) / b.soc if r.first_sum_of_costs and b.soc else float("nan")
    fs = r.first_solution_s if r.first_solution_s is not None else float("nan")
    tag = "held-out" if held else ""
    print(f"{seed:>4} {tag:>8} {wall:>7.2f} {cpu:>6.2f} {fs:>7.2f} {first:>7.3f} {ratio:>7.3f} "
          f"{s['makespan'] if s else '-':>8} {b.makespan!s:>4} {r.generated:>7} "
          f"{'yes' if ok else 'NO'}" + ("" if ok else f"  {r.status}: {r.message[:90]}"),
          flush=True)  # fmt: skip
    return {"wall": wall, "cpu": cpu, "first": first, "ratio": ratio, "ok": ok, "held": held}


def lab_summary(rows: list[dict]) -> None:
    for held in (False, True):
        part = [r for r in rows if r["held"] == held]
        if not part:
            continue
        solved = [r for r in part if r["ok"]]
        worst = max((r["ratio"] for r in solved), default=float("nan"))
        print(f"  {'held-out' if held else 'tuned'}: solved and valid {len(solved)}/{len(part)}, "
              f"worst wall {max(r['wall'] for r in part):.2f} s, worst final SoC/LB "
              f"{worst:.3f}, worst first SoC/LB "
              f"{max((r['first'] for r in solved), default=float('nan')):.3f}")  # fmt: skip


def step_time(n: int, steps: int = 2000) -> None:
    """CPU time of one PIBT step (the compiled kernel) from the start configuration."""
    from shapec.formers.astar import pibt

    p = labelled_instance(n, 0)
    for swap in (False, True):
        started = pibt.start(p, "pibt", time.perf_counter(), None, np.random.default_rng(0))
        if isinstance(started, PlanResult):
            raise SystemExit(started.message)
        gen, _ = started
        gen.swap = swap
        q = np.array([p.index(c) for c in p.starts], dtype=np.int32)
        order = pibt.order_of(pibt.initial_priorities(gen, q))
        c0 = time.process_time()
        for _ in range(steps):
            gen.next(q, order)
        us = (time.process_time() - c0) / steps * 1e6
        print(f"PIBT step, {n:,} agents, swap {'on' if swap else 'off'}: {us:.0f} us CPU")


class _CpuSpent(Exception):
    """Raised from the progress callback once the CPU budget is spent (``node_rate``)."""


def node_rate(n: int, timeout: float, cpu_budget: float | None = None) -> None:
    """LaCAM* alone (forward, no reversed seed, no LNS) for ``timeout`` seconds: node visits
    (low-level constraint sets tried, one PIBT call each) and configurations generated (new
    high-level nodes) per CPU second, beside the CPU time of one PIBT step on the instance.

    ``cpu_budget``: instead, the visits and configurations when the run (distances and set-up
    included) has spent that much CPU time, read from its progress reports (every 0.25 s of
    wall time), the wall limit ``timeout`` only a cap: "in 10 s of one core" on a loaded
    machine."""
    from shapec.formers.astar import lacam, pibt

    for goal in ("uniform", "block"):
        p = labelled_instance(n, 0, goal)
        t0, c0 = time.perf_counter(), time.process_time()
        if cpu_budget is not None:
            _visits_in_cpu(p, goal, timeout, cpu_budget)
            continue
        r = lacam.plan(p, deadline=t0 + timeout, rng=np.random.default_rng(0), reverse=False,
                       refine=False)  # fmt: skip
        cpu, wall = time.process_time() - c0, time.perf_counter() - t0
        gen, _ = pibt.start(p, "pibt", time.perf_counter(), None, np.random.default_rng(0))
        q = np.array([p.index(c) for c in p.starts], dtype=np.int32)
        order = pibt.order_of(pibt.initial_priorities(gen, q))
        c1 = time.process_time()
        for _ in range(200):
            gen.next(q, order)
        step = (time.process_time() - c1) / 200
        print(f"{goal} goals, {n:,} agents, {timeout:g} s: {r.expansions:,} visits, "
              f"{r.generated:,} configurations in {cpu:.2f} CPU s ({wall:.2f} wall, {r.status}, "
              f"first plan {r.first_solution_s or 0:.2f} s): {r.generated / cpu:,.0f} "
              f"configurations and {r.expansions / cpu:,.0f} visits a CPU s, "
              f"{1e6 * cpu / max(r.expansions, 1):.0f} us CPU a visit; one PIBT step from the "
              f"starts {1e6 * step:.0f} us", flush=True)  # fmt: skip


def _visits_in_cpu(p: GridProblem, goal: str, timeout: float, budget: float) -> None:
    """``node_rate``'s run until ``budget`` CPU seconds are spent (or the wall ``timeout``)."""
    from shapec.formers.astar import lacam

    seen: list[dict] = []
    t0, c0 = time.perf_counter(), time.process_time()

    def report(fields: dict) -> None:
        if "visits" in fields:
            seen.append({**fields, "cpu": time.process_time() - c0})
            if seen[-1]["cpu"] >= budget:
                raise _CpuSpent

    try:
        r = lacam.plan(p, deadline=t0 + timeout, rng=np.random.default_rng(0), reverse=False,
                       refine=False, progress=report)  # fmt: skip
        end = f"ended first: {r.status}, {r.message[:60]}"
    except _CpuSpent:
        end = "budget spent"
    last = seen[-1]
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024 if resource else float("nan")
    print(f"{goal} goals, {p.n:,} agents, {last['cpu']:.2f} CPU s ({budget:g} asked, "
          f"{time.perf_counter() - t0:.1f} wall, {end}): {last['visits']:,} visits, "
          f"{last['nodes']:,} configurations; the process's peak RSS so far {peak:,.0f} MB",
          flush=True)  # fmt: skip


def lower_bounds_soc(cost: np.ndarray) -> int:
    from scipy.optimize import linear_sum_assignment

    rows, cols = linear_sum_assignment(cost)
    return int(cost[rows, cols].sum())


def big(kind: str, n: int, side: int, timeout: float, seed: int) -> None:
    """One large instance (run in its own process: the peak memory is this run's)."""
    import resource

    p = big_instance(kind, n, side, seed)
    if p.labelled:
        lab_head()
        print(f"== labelled, {n:,} agents, {side}x{side} + 10% obstacles, {kind} goals, "
              f"--timeout {timeout:g}")
        print(LAB_HEAD)
        lab_row(p, timeout, seed, False)
    else:
        from shapec.formers.astar.bounds import bounds

        print(f"== anonymous (scalable), {n:,} robots, {side}x{side} + 10% obstacles, dense block "
              f"goal, --timeout {timeout:g}")
        t0, c0 = time.perf_counter(), time.process_time()
        r = scalable.plan(p, deadline=t0 + timeout)
        wall, cpu = time.perf_counter() - t0, time.process_time() - c0
        peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1e6  # before the bounds
        ok = r.paths is not None and bool(validate_plan(p.grid, p.starts, p.goals, r.paths))
        s = path_stats(r.paths, sequential=False) if r.paths is not None else None
        b = bounds(p, r.distances)
        # The exact sum-of-costs bound (the minimum-sum assignment), which the planner's
        # statistics skip beyond 3,000 robots (13 s at 10,000).
        cost = cost_matrix(p, r.distances).astype(np.int64) if r.distances is not None else None
        lsa = lower_bounds_soc(cost) if cost is not None else None
        soc = s["sum_of_costs"] if s else None
        fs = r.first_solution_s
        print(f"  wall {wall:.2f} s, cpu {cpu:.2f} s, makespan {s['makespan'] if s else '-'} "
              f"(nearest-goal bound {b.makespan}), sum of costs {soc} (assignment bound {lsa}, "
              f"{soc / lsa if soc and lsa else float('nan'):.3f} x), first plan "
              f"{fs if fs is None else round(fs, 2)} s at {r.first_sum_of_costs}, "
              f"valid {'yes' if ok else 'NO'}\n  {r.status}: {r.message}")  # fmt: skip
        print(f"  peak memory {peak:.2f} GB (this process, planning)", flush=True)
        return
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1e6
    print(f"  peak memory {peak:.2f} GB (this process)", flush=True)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sweep", action="store_true", help="the size sweep instead of the targets")
    ap.add_argument("--sizes", default="10,20,50,100,300,1000")
    ap.add_argument("--seeds", type=int, default=None, help="tuned seeds (targets 5, sweep 3)")
    ap.add_argument("--held-out", type=int, default=2, help="seeds after the tuned ones")
    ap.add_argument("--timeout", type=float, default=60.0)
    ap.add_argument("--lab-timeout", type=float, default=10.0, help="labelled rows' limit")
    ap.add_argument("--only", choices=("all", "anonymous", "labelled"), default="all")
    ap.add_argument("--goals", choices=("both", "block", "uniform"), default="both",
                    help="the labelled rows' goals")
    ap.add_argument("--big", metavar="KIND,N,SIDE", default=None,
                    help="one large instance: KIND uniform|block (labelled) or anonymous, "
                         "e.g. uniform,10000,256 (--timeout applies; --seeds is the seed)")
    ap.add_argument("--step-time", type=int, metavar="N", default=None,
                    help="the CPU time of one compiled PIBT step at N agents")
    ap.add_argument("--node-rate", type=int, metavar="N", default=None,
                    help="LaCAM's search alone at N agents: visits per CPU second "
                         "(--timeout applies)")
    ap.add_argument("--cpu-budget", type=float, metavar="S", default=None,
                    help="with --node-rate: the visits once the run has spent S CPU seconds "
                         "(--timeout: the wall cap)")
    args = ap.parse_args()
    if args.step_time:
        step_time(args.step_time)
        return
    if args.node_rate:
        node_rate(args.node_rate, args.timeout, args.cpu_budget)
        return
    if args.big:
        kind, n, side = args.big.split(",")
        big(kind, int(n), int(side), args.timeout, 0 if args.seeds is None else args.seeds)
        return
    if not args.sweep:
        goals = ("block", "uniform") if args.goals == "both" else (args.goals,)
        targets(5 if args.seeds is None else args.seeds, args.held_out, args.timeout,
                args.lab_timeout, args.only, goals)
        return
    args.seeds = 3 if args.seeds is None else args.seeds
    sizes = [int(v) for v in args.sizes.split(",")]
    head = (f"{'N':>5} {'map':>9} {'goal':>6} {'seed':>4} {'time s':>7} {'makespan':>8} "
            f"{'LB':>4} {'SoC':>7} {'LB':>7} {'gap':>6} {'method':>6} valid")  # fmt: skip
    print(head)
    rows = []
    for n in sizes:
        for obstacles in (0.0, 0.1):
            for goal in ("block", "organism"):
                for seed in range(args.seeds):
                    p = instance(n, obstacles, goal, seed)
                    t0 = time.perf_counter()
                    r = scalable.plan(p, deadline=t0 + 300)
                    wall = time.perf_counter() - t0
                    b = lower_bounds(cost_matrix(p, goal_distances(p)))
                    ok = (
                        r.paths is not None
                        and validate_plan(p.grid, p.starts, p.goals, r.paths).valid
                    )
                    s = path_stats(r.paths, sequential=False) if r.paths is not None else None
                    gap = (s["sum_of_costs"] / b.soc - 1) if s and b.soc else 0.0
                    side = p.grid.width
                    label = f"{side}x{side}" + ("+10%" if obstacles else "")
                    rows.append((n, obstacles, goal, side, wall, s, b, ok))
                    print(
                        f"{n:>5} {label:>9} {goal[:6]:>6} {seed:>4} {wall:>7.3f} "
                        f"{s['makespan'] if s else '-':>8} {b.makespan:>4} "
                        f"{s['sum_of_costs'] if s else '-':>7} {b.soc:>7} {gap:>6.1%} "
                        f"{r.message[:6]:>6} {'yes' if ok else 'NO'}",
                        flush=True,
                    )
    print("\nissue 4 targets:")
    t100 = [r for r in rows if r[0] == 100 and r[2] == "block" and r[1] == 0 and r[3] == 20]
    if t100:
        worst_t = max(r[4] for r in t100)
        worst_gap = max(r[5]["sum_of_costs"] / r[6].soc - 1 for r in t100)
        worst_mk = max(r[5]["makespan"] - r[6].makespan for r in t100)
        print(f"  100 robots, 20x20, dense block: worst time {worst_t:.3f} s (< 1), worst SoC gap "
              f"{worst_gap:.1%} (<= 5%), worst makespan excess {worst_mk} (<= 2), all valid: "
              f"{all(r[7] for r in t100)}")  # fmt: skip
    t1000 = [r for r in rows if r[0] == 1000 and r[3] == 64]
    if t1000:
        print(f"  1000 robots, 64x64: worst time {max(r[4] for r in t1000):.3f} s (< 30), all "
              f"valid: {all(r[7] for r in t1000)}")  # fmt: skip


if __name__ == "__main__":
    main()
