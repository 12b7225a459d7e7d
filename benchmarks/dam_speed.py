"""DAM former speed: real-time factor (simulated s per wall s, and per CPU s) by swarm size.

Each snake row runs a seeded DAM run (the defaults: se2 approach, recruitment by size) on a
snake long enough to keep the swarm recruiting for the whole run, to the time limit or
formation, and compares the wall time per physics step with a bare ``World.step`` over the
same bodies (robots driven with constant commands, no controllers, no sensing). ``--gear``
adds gear (1,148 modules) at the swarm rule's 1,448 robots: from its seed (``--gear 0``) and
grown from its first DEPTH levels pre-assembled (``--gear DEPTH``: the step late in the run,
with most robots docked, without simulating the hours before). The CPU columns are this
process' own time (``time.process_time``): on a machine shared with other work they measure
the step, where the wall clock also measures the waiting. Targets: 30 robots at least 300x
real time (a 400 s run in under 1.5 s), 500 robots at least 20x, gear at least 10x.

    python benchmarks/dam_speed.py [--robots 30 150 500] [--timeout 400] [--seed 0]
        [--gear DEPTH ...] [--gear-timeout 100] [--progress S]
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

from shapec.compiler.ir import Organism, build
from shapec.compiler.load import compile_file
from shapec.dsl.check import check
from shapec.dsl.expand import expand
from shapec.dsl.parser import parse_text
from shapec.dsl.tree import TreeNode
from shapec.formers.dam.config import DamConfig
from shapec.formers.dam.harness import Harness

GEAR = Path(__file__).resolve().parent.parent / "examples" / "gear.org"


def snake(k: int):
    node = TreeNode()
    for _ in range(k - 2):
        node = TreeNode((("M", node),))
    return build(f"snake{k}", TreeNode((("R", node),)))


def gear_levels(depth: int) -> Organism:
    """gear's modules up to ``depth`` steps from the seed (a subtree of its tree)."""

    def prune(node: TreeNode, d: int) -> TreeNode:
        if d == 0:
            return TreeNode()
        return TreeNode(tuple((side, prune(child, d - 1)) for side, child in node.children))

    text = GEAR.read_text()
    tree = parse_text(text, GEAR)
    return build("gear-levels", prune(expand(tree, check(tree)), depth))


def bare_step_cost(h: Harness, steps: int) -> float:
    """Wall seconds per World.step for the harness' world as it ended, bodies driven blindly."""
    world = h.world
    n = world.n
    rng = np.random.default_rng(0)
    v = np.full(n, 1.7)
    w = rng.uniform(-1, 1, n)
    world.set_velocity(v, w)
    t0 = time.perf_counter()
    for _ in range(steps):
        world.step()
    return (time.perf_counter() - t0) / steps


def measure(label: str, h: Harness, robots: int, modules: int, every: float = 0.0) -> None:
    t0, c0 = time.perf_counter(), time.process_time()
    shown = [0.0]

    def progress(t: float, docked: int) -> None:
        if every and t >= shown[0] + every:
            shown[0] = t
            print(f"  {label}: sim {t:7.1f} s, docked {docked:5d}, wall "
                  f"{time.perf_counter() - t0:7.1f} s, cpu {time.process_time() - c0:7.1f} s",
                  file=sys.stderr, flush=True)  # fmt: skip

    r = h.run(progress)
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    steps = h.world.steps
    ours = wall / steps
    bare = bare_step_cost(h, min(steps, 2000))
    print(f"{label:<14} {robots:6d} {modules:7d} {r.status:>8} {r.sim_time:7.1f} "
          f"{len(r.final_cells):6d} {wall:7.2f} {r.sim_time / wall:7.1f} {cpu:7.2f} "
          f"{r.sim_time / cpu:7.1f} {ours * 1e3:8.3f} {bare * 1e3:8.3f} {ours / bare:6.2f}",
          flush=True)  # fmt: skip


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--robots", type=int, nargs="*", default=[30, 150, 500])
    ap.add_argument("--timeout", type=float, default=400.0)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--approach", default="se2")
    ap.add_argument("--gear", type=int, nargs="*", default=[], metavar="DEPTH",
                    help="gear rows: 0 from the seed, DEPTH from its first DEPTH levels")
    ap.add_argument("--gear-timeout", type=float, default=100.0)
    ap.add_argument("--progress", type=float, default=0.0, metavar="S",
                    help="gear rows: print sim time, docked, wall and cpu every S sim seconds")
    args = ap.parse_args()
    print(f"{'row':<14} {'robots':>6} {'modules':>7} {'status':>8} {'sim s':>7} {'docked':>6} "
          f"{'wall s':>7} {'RTF':>7} {'cpu s':>7} {'cpu RTF':>7} {'step ms':>8} {'bare ms':>8} "
          f"{'ratio':>6}")  # fmt: skip
    for n in args.robots:
        modules = 30 if n <= 30 else 40
        cfg = DamConfig(robots=n, timeout=args.timeout, approach=args.approach)
        measure("snake", Harness(snake(modules), cfg, args.seed), n, modules)
    if args.gear:
        gear = compile_file(GEAR)
        cfg = DamConfig(timeout=args.gear_timeout, approach=args.approach)
        for depth in args.gear:
            source = gear_levels(depth) if depth else None
            h = Harness(gear, cfg, args.seed, source=source)
            label = f"gear from {len(source)}" if source else "gear"
            measure(label, h, h.n, len(gear), args.progress)


if __name__ == "__main__":
    main()
