"""Steps per second of ``World.step``: compiled or numpy, lone robots outside the space or not.

Robots are driven by random wheel commands (new ones every 20 steps, as a controller would set
them) at the thesis' density of about 30 robots on 20 x 20 (``--density`` robots per unit area
for another). For each size it prints our steps per CPU second of the process (both threads;
best of three runs) and the real-time factor on that clock (simulated seconds per CPU second at
dt = 0.05), the same world stepped in numpy (``World(compiled=False)``; above
``world.KERNEL_MIN`` robots the default is the compiled step), with every robot in the space
(``World(lone=False)``), the bare ``space.step`` rate of our space as it ended (the substeps
included; the lone robots are not in it, and nobody is driven), how many robots were in the
space at the end, and the deepest overlap of two squares seen. The runs of one size are the
same to the bit (the script checks it for the compiled and numpy worlds).

    python benchmarks/sim_speed.py [--steps N] [--sizes 30,150,500] [--density D]
"""

from __future__ import annotations

import argparse
import math
import time

import numpy as np

from shapec.sim.world import World


def build(n: int, seed: int, density: float, lone: bool, compiled: bool | None = None) -> World:
    """n robots on a jittered grid, random headings, in a square arena of this density."""
    side = math.sqrt(n / density)
    rng = np.random.default_rng(seed)
    world = World(side, side, lone=lone, compiled=compiled)
    g = math.ceil(math.sqrt(n))
    gap = (side - 2.0) / g
    poses = [(1.5 + (k % g) * gap + rng.uniform(-0.2, 0.2),
              1.5 + (k // g) * gap + rng.uniform(-0.2, 0.2),
              rng.uniform(-math.pi, math.pi)) for k in range(n)]  # fmt: skip
    world.add_robots(poses)
    return world


def drive(world: World, steps: int, seed: int) -> float:
    """CPU seconds of the process for ``steps`` World steps with random wheel commands."""
    rng = np.random.default_rng(seed)
    n = world.n
    t0 = time.process_time()
    for s in range(steps):
        if s % 20 == 0:
            world.set_wheels(rng.uniform(-0.2, 1.2, n), rng.uniform(-0.2, 1.2, n))
        world.step()
    return time.process_time() - t0


def bare(world: World, steps: int) -> float:
    """CPU seconds for the same number of plain ``space.step`` calls on the same space."""
    space = world._space  # the benchmark measures the simulator's own internals
    h = world.dt / world.substeps
    t0 = time.process_time()
    for _ in range(steps * world.substeps):
        space.step(h)
    return time.process_time() - t0


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=0, help="steps per size (default: by size)")
    ap.add_argument("--sizes", default="30,150,500")
    ap.add_argument("--density", type=float, default=30.0 / 400.0)
    args = ap.parse_args()
    head = ("robots", "steps/s", "x real", "numpy/s", "all in/s", "bare/s", "inside", "overlap")
    print("{:>6} {:>9} {:>7} {:>9} {:>9} {:>9} {:>7} {:>8}".format(*head))
    for n in (int(s) for s in args.sizes.split(",")):
        steps = args.steps or max(200, 120_000 // n)
        rates, worlds = [], []
        for lone, compiled in ((True, None), (True, False), (False, None)):
            world = build(n, 1, args.density, lone, compiled)
            drive(world, 20, seed=2)  # warm up: first contacts, caches
            # Best of three: the machine is shared, and the minimum is the least disturbed.
            rates.append(steps / min(drive(world, steps, seed=3 + r) for r in range(3)))
            worlds.append(world)
        lone_world, numpy_world = worlds[0], worlds[1]
        if not np.array_equal(lone_world.poses(), numpy_world.poses()):
            raise SystemExit(f"{n} robots: the compiled and the numpy step differ")
        plain = steps / min(bare(lone_world, steps) for _ in range(3))
        inside = int(lone_world._inside.sum())
        print(f"{n:>6} {rates[0]:>9.0f} {rates[0] * lone_world.dt:>7.0f} {rates[1]:>9.0f} "
              f"{rates[2]:>9.0f} {plain:>9.0f} {inside:>7} "
              f"{lone_world.max_overlap():>8.3f}")  # fmt: skip

if __name__ == "__main__":
    main()
