"""Self-repair: ``shapec form ORGANISM --algo dam --fault drop=K`` per seed.

Prints, per seed: status, simulated time, validity, the drops (and how many of the dropped
modules had modules below them), vacancies reported and filled, the modules that left for a
repair (cut off below a dropped module, taken off as a blocking part), the mean time a vacancy
stood open and the wall time. Usage:
``python benchmarks/dam_repair.py lizard --fault drop=3 --seeds 0-9``.

``--closed N``: closed vacancies. The seed's own decision (``shapec.formers.dam.closure``, on the
whole organism with one module's subtree gone) lists the modules whose drop needs a blocking
part taken off; N of them, evenly spread, are each dropped once the organism first stood (one
run each, the first seed of ``--seeds``), and each run prints whether the organism was formed
again, valid, and the modules that left. It also prints how many modules' drops need a
blocking part and for how many the seed finds none.
"""

from __future__ import annotations

import argparse
import time
from collections import Counter
from pathlib import Path

from shapec.compiler.dam import plan_list, sequence
from shapec.compiler.ir import Organism
from shapec.compiler.load import compile_file
from shapec.formers.dam.closure import decide
from shapec.formers.dam.config import DamConfig
from shapec.formers.dam.faults import parse_faults
from shapec.formers.dam.harness import Harness, drop_at
from shapec.formers.dam.holds import recruit_holds
from shapec.formers.dam.subtrees import Node, below, branch_nodes, plan_nodes
from shapec.formers.dam.validate import validate
from shapec.shipped import resolve_file


def _seeds(text: str) -> list[int]:
    lo, _, hi = text.partition("-")
    return list(range(int(lo), int(hi or lo) + 1))


def _tree(org: Organism, cfg: DamConfig) -> tuple[dict[int, Node], dict | None]:
    """The seed's tree and, in parallel recruitment, its holds (what a run's seed knows)."""
    if cfg.recruit_for(len(org)) == "parallel":
        return branch_nodes(0, (0, 0), 0, list(sequence(org)), True), recruit_holds(org, cfg)
    return plan_nodes(0, (0, 0), 0, 0, tuple(plan_list(org))), None


def _closed(org: Organism, cfg: DamConfig) -> tuple[list[tuple[int, tuple, tuple]], int]:
    """The modules whose drop needs a blocking part: (id, cell, roots); and how many drops
    the seed finds no blocking part for."""
    tree, holds = _tree(org, cfg)
    closed, stuck = [], 0
    for m in sorted(tree)[1:]:
        lost = below(tree, m)
        cells = {n.cell: k for k, n in tree.items() if k not in lost}
        d = decide(tree, cells, lost, tree[m].parent, holds)
        stuck += not d.feasible
        if d.roots:
            closed.append((m, tree[m].cell, d.roots))
    return closed, stuck


def closed_runs(org: Organism, count: int, seed: int, cfg: DamConfig) -> None:
    closed, stuck = _closed(org, cfg)
    print(f"{org.name}: {len(org) - 1} modules could drop; {len(closed)} need a blocking part, "
          f"for {stuck} the seed finds none", flush=True)  # fmt: skip
    picks = [closed[round(k * (len(closed) - 1) / max(1, count - 1))] for k in range(count)]
    formed = 0
    for m, cell, roots in dict.fromkeys(picks) if closed else ():
        wall0 = time.perf_counter()
        harness = drop_at(cell)(org, cfg, seed, faults=parse_faults(["drop=1", "drop_by=1"]))
        result = harness.run()
        ok = result.status == "formed" and validate(result).valid and len(result.repairs) == 1
        formed += ok
        cut, blocking = result.repair_left or (0, 0)
        first = min((e.time for e in harness.events if e.kind == "finished"), default=0.0)
        print(f"module {m} at {cell} (blocking roots {list(roots)}): {result.status} "
              f"{result.sim_time:.1f} s (first formed {first:.1f} s)  valid "
              f"{validate(result).valid}  left: cut off {cut}, blocking {blocking}  mean "
              f"repair {sum(result.repairs) / max(1, len(result.repairs)):.1f} s  "
              f"({time.perf_counter() - wall0:.1f} s wall)", flush=True)  # fmt: skip
    print(f"closed vacancies formed again: {formed} of {len(dict.fromkeys(picks))}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("organism")
    parser.add_argument("--fault", action="append", default=[])
    parser.add_argument("--seeds", default="0-9")
    parser.add_argument("--closed", type=int, default=0, help="closed vacancies: runs")
    parser.add_argument("--timeout", type=float, default=0.0, help="simulated limit (0: auto)")
    args = parser.parse_args()
    org = compile_file(resolve_file(Path(args.organism), (".org",)))
    cfg = DamConfig(timeout=args.timeout)
    if args.closed:
        closed_runs(org, args.closed, _seeds(args.seeds)[0], cfg)
        return
    faults = parse_faults(args.fault)
    formed = 0
    totals: Counter[str] = Counter()
    for seed in _seeds(args.seeds):
        wall0 = time.perf_counter()
        harness = Harness(org, cfg, seed, faults=faults)
        result = harness.run()
        kinds = Counter(e.kind for e in harness.events)
        repairs = result.repairs or ()
        mean = f"{sum(repairs) / len(repairs):.1f}" if repairs else "-"
        ok = result.status == "formed" and validate(result).valid
        formed += ok and len(repairs) == faults.drop
        cut, blocking = result.repair_left or (0, 0)
        inner = sum(1 for e in harness.events if e.kind == "vacancy" and " below it" in e.text)
        totals.update(cut=cut, blocking=blocking, inner=inner)
        print(f"seed {seed}: {result.status:<8} {result.sim_time:6.1f} s  valid "
              f"{validate(result).valid}  drops {kinds['dropped']} ({inner} with modules "
              f"below)  vacancies {kinds['vacancy']}  repairs {len(repairs)}  left: cut off "
              f"{cut}, blocking {blocking} ({kinds['dismantle']} dismantles)  mean repair "
              f"{mean} s  ({time.perf_counter() - wall0:.1f} s wall)", flush=True)  # fmt: skip
    print(f"formed again with every repair: {formed} of {len(_seeds(args.seeds))}; drops with "
          f"modules below {totals['inner']}; modules left: cut off {totals['cut']}, blocking "
          f"{totals['blocking']}")  # fmt: skip


if __name__ == "__main__":
    main()
