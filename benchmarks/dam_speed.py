"""DAM former speed: real-time factor (simulated s per wall s) for 30, 150 and 500 robots.

Each row runs a seeded DAM run (ompl approach, sequential recruitment) on a snake long enough
to keep the swarm recruiting for the whole run, to the time limit or formation, and compares
the wall time per physics step with a bare ``World.step`` over the same bodies (robots driven
with constant commands, no controllers, no sensing). Targets: 30 robots at least 300x real time
(a 400 s run in under 1.5 s), 500 robots at least 20x.

    python benchmarks/dam_speed.py [--robots 30 150 500] [--timeout 400] [--seed 0]
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from shapec.compiler.ir import build
from shapec.dsl.tree import TreeNode
from shapec.formers.dam.config import DamConfig
from shapec.formers.dam.harness import Harness


def snake(k: int):
    node = TreeNode()
    for _ in range(k - 2):
        node = TreeNode((("M", node),))
    return build(f"snake{k}", TreeNode((("R", node),)))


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


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--robots", type=int, nargs="+", default=[30, 150, 500])
    ap.add_argument("--timeout", type=float, default=400.0)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--approach", default="se2")
    args = ap.parse_args()
    print(f"{'robots':>6} {'modules':>7} {'status':>8} {'sim s':>7} {'wall s':>7} {'RTF':>7} "
          f"{'step ms':>8} {'bare ms':>8} {'ratio':>6}")  # fmt: skip
    for n in args.robots:
        modules = 30 if n <= 30 else 40
        cfg = DamConfig(robots=n, timeout=args.timeout, approach=args.approach)
        h = Harness(snake(modules), cfg, args.seed)
        t0 = time.perf_counter()
        r = h.run()
        wall = time.perf_counter() - t0
        steps = h.world.steps
        ours = wall / steps
        bare = bare_step_cost(h, min(steps, 2000))
        rtf = r.sim_time / wall
        print(f"{n:6d} {modules:7d} {r.status:>8} {r.sim_time:7.1f} {wall:7.2f} {rtf:7.1f} "
              f"{ours * 1e3:8.3f} {bare * 1e3:8.3f} {ours / bare:6.2f}")  # fmt: skip


if __name__ == "__main__":
    main()
