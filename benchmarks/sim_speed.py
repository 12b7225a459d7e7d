"""Steps per second of ``World.step`` against a bare pymunk step of the same bodies.

Robots are driven by random wheel commands (new ones every 20 steps, as a controller would set
them) at the thesis' density of about 30 robots on 20 x 20. For each size it prints our steps
per second (best of three runs), the real-time factor (simulated seconds per wall second at
dt = 0.05), the bare ``space.step`` rate of the very same space (the substeps included), our
overhead over it, and the deepest overlap of two squares seen.

    python benchmarks/sim_speed.py [--steps N] [--sizes 30,150,500]
"""

from __future__ import annotations

import argparse
import math
import time

import numpy as np

from shapec.sim.world import World


def build(n: int, seed: int) -> World:
    """n robots on a jittered grid, random headings, in an arena of the thesis' density."""
    side = math.sqrt(n / 30.0) * 20.0
    rng = np.random.default_rng(seed)
    world = World(side, side)
    g = math.ceil(math.sqrt(n))
    gap = (side - 2.0) / g
    for k in range(n):
        x = 1.5 + (k % g) * gap + rng.uniform(-0.2, 0.2)
        y = 1.5 + (k // g) * gap + rng.uniform(-0.2, 0.2)
        world.add_robot(x, y, rng.uniform(-math.pi, math.pi))
    return world


def drive(world: World, steps: int, seed: int) -> float:
    """Wall seconds for ``steps`` World steps with random wheel commands."""
    rng = np.random.default_rng(seed)
    n = world.n
    t0 = time.perf_counter()
    for s in range(steps):
        if s % 20 == 0:
            world.set_wheels(rng.uniform(-0.2, 1.2, n), rng.uniform(-0.2, 1.2, n))
        world.step()
    return time.perf_counter() - t0


def bare(world: World, steps: int) -> float:
    """Wall seconds for the same number of plain ``space.step`` calls on the same space."""
    space = world._space  # the benchmark measures the simulator's own internals
    h = world.dt / world.substeps
    t0 = time.perf_counter()
    for _ in range(steps * world.substeps):
        space.step(h)
    return time.perf_counter() - t0


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=0, help="steps per size (default: by size)")
    ap.add_argument("--sizes", default="30,150,500")
    args = ap.parse_args()
    head = ("robots", "steps/s", "x real", "bare/s", "overhead", "overlap")
    print("{:>6} {:>9} {:>7} {:>9} {:>8} {:>8}".format(*head))
    for n in (int(s) for s in args.sizes.split(",")):
        steps = args.steps or max(200, 120_000 // n)
        world = build(n, seed=1)
        drive(world, 20, seed=2)  # warm up: first contacts, caches
        # Best of three: the machine is shared, and the minimum is the least disturbed figure.
        ours = min(drive(world, steps, seed=3 + r) for r in range(3))
        plain = min(bare(world, steps) for _ in range(3))
        rate = steps / ours
        print(
            f"{n:>6} {rate:>9.0f} {rate * world.dt:>7.0f} {steps / plain:>9.0f} "
            f"{ours / plain:>7.2f}x {world.max_overlap():>8.3f}"
        )


if __name__ == "__main__":
    main()
