"""The world's steps against the whole control tick of a DAM run, after the first ticks.

Runs ``dam_speed.py``'s swarm row (a seeded snake run, se2 approach) at N robots with
``World.step`` and ``Harness._tick`` timed on the main thread's CPU clock, leaving out the
first ``--skip`` ticks (first contacts, caches: one-time costs), and prints the setup and
run CPU of the process (both threads), the tick and the world's steps in microseconds per
tick, and how many robots were in the space at the end. ``--no-overlap`` runs the world
without its worker thread (the same run, bit for bit; the worker's time is on the process'
clock, not on the main thread's).

    python benchmarks/world_share.py [--robots 30 1448 10000] [--timeout S] [--skip 5]
        [--no-overlap]
"""

from __future__ import annotations

import argparse
import time
from typing import Any

from dam_speed import default_timeout, snake

from shapec.formers.dam.config import DamConfig
from shapec.formers.dam.harness import Harness
from shapec.sim import world as sim_world
from shapec.sim.world import World


def share(robots: int, timeout: float, skip: int) -> str:
    """One row: setup and run CPU, the tick and the world's steps per tick."""
    spent = {"tick": 0.0, "world": 0.0, "ticks": 0}
    step, tick = World.step, Harness._tick

    def timed_step(self: World) -> None:
        t0 = time.thread_time()
        step(self)
        spent["world"] += time.thread_time() - t0

    def timed_tick(self: Harness, *args: Any, **kwargs: Any) -> Any:
        t0 = time.thread_time()
        out = tick(self, *args, **kwargs)
        spent["tick"] += time.thread_time() - t0
        spent["ticks"] += 1
        if spent["ticks"] == skip:
            spent["tick"] = spent["world"] = 0.0
        return out

    World.step, Harness._tick = timed_step, timed_tick  # type: ignore[method-assign]
    try:
        c0 = time.process_time()
        cfg = DamConfig(robots=robots, timeout=timeout, approach="se2")
        h = Harness(snake(30 if robots <= 30 else 40), cfg, 0)
        setup = time.process_time() - c0
        h.run()
        run = time.process_time() - c0 - setup
    finally:
        World.step, Harness._tick = step, tick  # type: ignore[method-assign]
    ticks = spent["ticks"] - skip
    inside = int(h.world._inside.sum())  # the benchmark reads the world's own bookkeeping
    return (f"{robots:>6} {setup:>9.2f} {run:>7.2f} {ticks:>6} {spent['tick'] / ticks * 1e6:>9.0f} "
            f"{spent['world'] / ticks * 1e6:>9.0f} {spent['world'] / spent['tick']:>6.1%} "
            f"{inside:>6}")  # fmt: skip


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--robots", type=int, nargs="*", default=[30, 1448, 10000])
    ap.add_argument("--timeout", type=float, default=0.0, help="simulated s (0: by size)")
    ap.add_argument("--skip", type=int, default=5, help="ticks left out at the start")
    ap.add_argument("--no-overlap", action="store_true", help="no worker thread in the world")
    args = ap.parse_args()
    sim_world.OVERLAP = not args.no_overlap
    print(f"{'robots':>6} {'setup cpu':>9} {'run cpu':>7} {'ticks':>6} {'tick us':>9} "
          f"{'world us':>9} {'share':>6} {'inside':>6}")  # fmt: skip
    for n in args.robots:
        print(share(n, args.timeout or default_timeout(n), args.skip), flush=True)


if __name__ == "__main__":
    main()
