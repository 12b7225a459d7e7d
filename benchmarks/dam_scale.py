"""DAM on organisms beyond the thesis: lizard, snowflake, imported bitmaps, gear, Table 3.4.

Every row runs the DAM former with its defaults (se2 approach, recruitment by size, the swarm
size rule, the time limit by size: 4 s a module, at least 400 s) unless the row (or
``--param timeout=S``) says otherwise, and prints how many seeds formed (and how many of them
within the thesis' 400 s), the mean
formation time of the formed runs, the mean redundant recruits and the real-time factor
(simulated s per wall s, one run per process). The bitmaps (benchmarks/data/*.txt) go through
``shapec import`` first (its default: a sibling order that keeps every module reachable
where one exists). Table 3.4 is Cross with 10 robots and the seed
near the walls, beside the thesis' mean times.

Targets (issue 11): lizard 10/10, snowflake 5/5, each import 5/5, gear 3/3 with at most 1,500
robots at >= 10x real time, Table 3.4 >= 95% formed at every place with means within 1.3x the
thesis'.

The formation table (``--rows formation``, issue 22) runs gear and imported blocks of 1,600
and 2,500 modules (40 x 40 and 50 x 50, drawn without ``@``: ``import`` puts the seed at the
centre) one run a process, seed 0 (looked at while changing the model) and seed 1 (kept aside)
unless ``--seeds`` or ``--formation-seeds`` says otherwise, and prints per run: formed?,
modules docked, simulated time and its limit, wall time, real-time factor, CPU us per robot per
simulated second and the process's peak memory. ``--blocks 40 50 70`` sets the block sides
(70 x 70: 4,900 modules). ``--phases S`` prints, every S simulated seconds of each formation
run, the modules docked and the recruitment sides by phase (calling, engaged, held...), and
how long the held sides' chains are (``held 1:5 2:3``: five held sides wait for a side that
is not held itself, three for a held side that waits for one that is not).

    python benchmarks/dam_scale.py [--rows lizard snowflake imports gear table34 formation]
        [--seeds N] [--jobs 2] [--param NAME=VALUE] [--blocks SIDE ...]
        [--formation-seeds S ...] [--phases S]
"""

from __future__ import annotations

import argparse
import resource
import statistics
import time
from collections import Counter
from collections.abc import Callable
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

from shapec.cli.import_ import imported_source
from shapec.compiler.load import compile_file, compile_text
from shapec.formers.dam.config import THESIS_TIMEOUT, DamConfig, apply_params
from shapec.formers.dam.harness import Harness, run_dam
from shapec.formers.dam.validate import validate
from shapec.lattice import child_pose

ROOT = Path(__file__).resolve().parent.parent
EXAMPLES = ROOT / "examples"
DATA = Path(__file__).resolve().parent / "data"
IMPORTS = ("plus2", "block12", "comb", "ring", "word")
#: Table 3.4 (Cross, 10 robots): the thesis' mean formation time [s] per seed place.
TABLE34 = {"right": 138, "left": 145, "right-bottom": 169, "left-top": 179}


def organism(name: str):
    if name in IMPORTS:  # as `shapec import` writes it
        path = DATA / f"{name}.txt"
        text = path.read_text()
        source = imported_source(text, path)
        return compile_text(source, f"{name}.org")
    if name.startswith("block") and name[5:].isdigit():  # a side x side block, seed at the centre
        side = int(name[5:])
        text = ("#" * side + "\n") * side
        return compile_text(imported_source(text, Path(f"{name}.txt")), f"{name}.org")
    return compile_file(EXAMPLES / f"{name}.org")


def one(job: tuple[str, DamConfig, int]) -> tuple[str, float, int, float, bool, int, int]:
    name, cfg, seed = job
    org = organism(name)
    t0 = time.perf_counter()
    r = run_dam(org, cfg, seed)
    wall = time.perf_counter() - t0
    red = r.organism_stats["redundant_recruits"]
    return (r.status, r.sim_time, red, wall, validate(r).valid, len(r.final_cells), r.robots)


def row(pool, label: str, name: str, cfg: DamConfig, seeds: int, thesis: float | None = None):
    t0 = time.perf_counter()
    got = list(pool.map(one, [(name, cfg, s) for s in range(seeds)]))
    formed = [g for g in got if g[0] == "formed" and g[4]]
    early = sum(1 for g in formed if g[1] <= THESIS_TIMEOUT)
    mean = statistics.mean(g[1] for g in formed) if formed else float("nan")
    rtf = sum(g[1] for g in got) / max(sum(g[3] for g in got), 1e-9)
    modules = len(organism(name))
    short = [f"{g[5]}/{modules}" for g in got if g[0] != "formed"]
    ratio = f"{mean / thesis:5.2f}" if thesis else "    -"
    print(f"{label:<22} {modules:>5} {got[0][6]:>6} {len(formed):>3}/{seeds:<3} {early:>5} "
          f"{mean:7.1f} "
          f"{ratio} {statistics.mean(g[2] for g in got):6.1f} {rtf:6.1f}x "
          f"{time.perf_counter() - t0:6.0f}  {' '.join(short)}", flush=True)  # fmt: skip


def phases(harness: Harness, every: float, label: str) -> Callable[[float, int], None]:
    """A progress callback printing, every ``every`` simulated seconds, the docked count, the
    sides by phase and the held sides by the length of their chain of holds."""
    shown = [-1]

    def show(t: float, docked: int) -> None:
        if int(t // every) == shown[0]:
            return
        shown[0] = int(t // every)
        at = {}
        for brain in harness.ctrl.modules.values():
            for sess in brain.sessions.values():
                at[child_pose(brain.cell, brain.heading, sess.letter)[0]] = (brain, sess)
        count = Counter(sess.phase for _, sess in at.values())
        chains: Counter[int] = Counter()
        for brain, sess in at.values():
            k, here = 0, (brain, sess)
            while here is not None and here[1].phase == "held" and k < len(at):
                k += 1
                waits = {w[0]: w[1] for w in here[1].waits}
                miss = here[0].missing(here[1])
                here = at.get(waits[miss[0]]) if miss else None
            if k:
                chains[k] += 1
        sides = " ".join(f"{p} {c}" for p, c in sorted(count.items()))
        held = " ".join(f"{k}:{c}" for k, c in sorted(chains.items()))
        print(f"  {label} {t:8.1f} s {docked:6d} docked  {sides}  (held {held or '-'})",
              flush=True)  # fmt: skip

    return show


def formed_run(
    job: tuple[str, DamConfig, int, float],
) -> tuple[str, int, int, float, float, float, float, float, float, str]:
    """One formation-table run in its own process: (status, docked, robots, sim s, limit s,
    wall s, CPU s, peak MB, valid, why not formed); with ``every`` > 0 the sides by phase
    printed every ``every`` simulated seconds."""
    from shapec.formers.dam.blocked import summary

    name, cfg, seed, every = job
    org = organism(name)
    t0, c0 = time.perf_counter(), time.process_time()
    if every > 0:
        harness = Harness(org, cfg, seed)
        r = harness.run(phases(harness, every, f"{name} seed {seed}"))
    else:
        r = run_dam(org, cfg, seed)
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024  # KiB on Linux
    cells = set(org.cells())
    docked = sum(1 for c in r.final_cells if c in cells)
    valid = validate(r).valid
    return (r.status, docked, r.robots, r.sim_time, r.config.timeout, wall, cpu, peak, valid,
            summary(list(r.undocked)))  # fmt: skip


def formation(
    names: list[str], cfg: DamConfig, seeds: list[int], jobs: int, every: float = 0.0
) -> None:
    """The formation table: one line per organism and seed."""
    print(f"{'organism':<10} {'mods':>5} {'robots':>6} {'seed':>4} {'formed':>6} {'docked':>6} "
          f"{'sim s':>7} {'limit':>6} {'wall s':>7} {'RTF':>6} {'us/r/s':>6} {'peak MB':>7}"
          "  why not")  # fmt: skip
    todo = [(name, cfg, s, every) for name in names for s in seeds]
    with ProcessPoolExecutor(jobs, max_tasks_per_child=1) as pool:
        for (name, _, seed, _), got in zip(todo, pool.map(formed_run, todo), strict=True):
            status, docked, robots, sim, limit, wall, cpu, peak, valid, why = got
            ok = "yes" if status == "formed" and valid else "no"
            modules = len(organism(name))
            print(f"{name:<10} {modules:>5} {robots:>6} {seed:>4} {ok:>6} {docked:>6} "
                  f"{sim:7.1f} {limit:6.0f} {wall:7.0f} {sim / wall:5.1f}x "
                  f"{cpu / robots / max(sim, 1e-9) * 1e6:6.0f} {peak:7.0f}  {why}",
                  flush=True)  # fmt: skip


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rows", nargs="+", default=["lizard", "snowflake", "imports", "gear",
                                                 "table34"])  # fmt: skip
    ap.add_argument("--seeds", type=int, default=0, help="seeds per row (0: the target's)")
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--param", action="append", default=[])
    ap.add_argument(
        "--blocks",
        type=int,
        nargs="+",
        default=[40, 50],
        help="formation table: block sides (default 40 50: 1,600 and 2,500 modules)",
    )
    ap.add_argument(
        "--formation-seeds",
        type=int,
        nargs="+",
        default=None,
        help="formation table: the seeds (default 0 and 1, 1 kept aside)",
    )
    ap.add_argument(
        "--formation-only",
        nargs="+",
        default=None,
        help="formation table: only these organisms (gear, block40, ...)",
    )
    ap.add_argument(
        "--phases",
        type=float,
        default=0.0,
        metavar="S",
        help="formation table: print the sides by phase every S simulated seconds",
    )
    args = ap.parse_args()
    base = apply_params(DamConfig(), args.param)

    def n(default: int) -> int:
        return args.seeds or default

    if set(args.rows) - {"formation"}:
        print(f"{'row':<22} {'mods':>5} {'robots':>6} {'formed':>7} {'<=400':>5} {'mean s':>7} "
              f"{'/thes':>5} {'redund':>6} {'RTF':>7} {'wall s':>6}  "
              "not formed (docked)")  # fmt: skip
    with ProcessPoolExecutor(args.jobs) as pool:
        if "lizard" in args.rows:
            row(pool, "lizard", "lizard", base, n(10))
        if "snowflake" in args.rows:
            row(pool, "snowflake", "snowflake", base, n(5))
        if "imports" in args.rows:
            for name in IMPORTS:
                row(pool, f"import {name}", name, base, n(5))
        if "gear" in args.rows:
            row(pool, "gear", "gear", base, n(3))
        if "table34" in args.rows:
            for place, thesis in TABLE34.items():
                cfg = apply_params(base, ["robots=10", f"seed_at={place}"])
                row(pool, f"Table 3.4 {place}", "cross", cfg, n(20), thesis)
    if "formation" in args.rows:
        names = args.formation_only or ["gear", *(f"block{b}" for b in args.blocks)]
        seeds = args.formation_seeds or list(range(args.seeds or 2))
        formation(names, base, seeds, args.jobs, args.phases)


if __name__ == "__main__":
    main()
