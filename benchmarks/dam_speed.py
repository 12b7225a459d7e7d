"""DAM former speed by swarm size: our step against a bare pymunk step, real time, setup, memory.

Each swarm row (``--robots``: 30, 300, 1,000, 3,000 and 10,000 by default) runs in a process of
its own (so that its peak memory is its own): a seeded DAM run (the defaults: se2 approach,
recruitment by size) of a snake long enough to keep the swarm recruiting, for the row's
simulated time (``--timeout``, else 400 s up to 300 robots, 100 s at 1,000, 40 s at 3,000 and
20 s above). It prints the setup (organism and ``Harness``: arena, start poses, world,
controllers; wall and CPU), the run's wall and CPU time, the real-time factor on both clocks,
the CPU microseconds per robot per simulated second, our CPU time per physics step against a
bare ``World.step`` of the same bodies as the run ended (robots driven with constant commands,
no controllers, no sensing: the pymunk step and its batch transfers; CPU time too, so that the
ratio holds on a busy machine) and their ratio, the process' peak resident memory and the
trace's samples (float32 poses and int8 states, 13 bytes a robot a sample).
``--gear`` adds gear (1,148 modules) at the swarm rule's 1,448 robots: from its seed
(``--gear 0``) and grown from its first DEPTH levels pre-assembled (``--gear DEPTH``). The CPU
columns are the process' own time (``time.process_time``): on a machine shared with other
work they measure the step, where the wall clock also measures the waiting. Targets (issue
22): the step within 1.3x the bare step at 1,000 robots and above, 30 robots at least 300x real
time, 10,000 robots at least 5x with setup within 10 s and at most 4 GB.
``--compiled`` runs each row as a sweep's worker would: the compiled kernels (numba) load in the
run's setup (the setup column counts it) and the run uses them at any size (the same run, bit
for bit); without it a row of at most 200 robots whose time limit does not repay the load
(``shapec.formers.dam.compiled``) runs the numpy paths. ``--parts N`` runs the row of N
robots once more with each part of the control tick timed on the thread's CPU clock (the
world's steps, the sensor frame, the channels, the controllers' states (and within Flocking
the refills of the robots' random blocks), the metrics): microseconds per tick and share of
the tick.

    python benchmarks/dam_speed.py [--robots 30 300 1000 3000 10000] [--timeout S] [--seed 0]
        [--gear DEPTH ...] [--gear-timeout 100] [--progress S] [--parts N] [--compiled]
"""

from __future__ import annotations

import argparse
import json
import resource
import subprocess
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from shapec.compiler.ir import Organism, build
from shapec.compiler.load import compile_file
from shapec.dsl.check import check
from shapec.dsl.expand import expand
from shapec.dsl.parser import parse_text
from shapec.dsl.tree import TreeNode
from shapec.formers.dam.channels import Channels
from shapec.formers.dam.config import DamConfig
from shapec.formers.dam.controller import SwarmController
from shapec.formers.dam.harness import Harness
from shapec.formers.dam.metrics import Metrics
from shapec.formers.dam.sensors import Sensors
from shapec.formers.dam.streams import Streams
from shapec.sim import compiled, sensing
from shapec.sim import world as sim_world
from shapec.sim.world import World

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
    """CPU seconds per World.step for the harness' world as it ended, bodies driven blindly."""
    world = h.world
    n = world.n
    rng = np.random.default_rng(0)
    v = np.full(n, 1.7)
    w = rng.uniform(-1, 1, n)
    world.set_velocity(v, w)
    c0 = time.process_time()
    for _ in range(steps):
        world.step()
    return (time.process_time() - c0) / steps


def measure(label: str, h: Harness, robots: int, modules: int, every: float = 0.0,
            setup: tuple[float, float] = (0.0, 0.0)) -> dict[str, object]:  # fmt: skip
    """Run ``h`` to its end and time it against the bare step; the row's figures."""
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
    bare = bare_step_cost(h, min(steps, 200 if robots > 3000 else 2000))
    return {
        "row": label, "robots": robots, "modules": modules, "status": r.status,
        "sim": r.sim_time, "docked": len(r.final_cells), "setup": setup[0],
        "setup_cpu": setup[1], "wall": wall,
        "cpu": cpu, "step_ms": cpu / steps * 1e3, "bare_ms": bare * 1e3,
        "peak_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1e3,
        "trace_mb": (r.trace.poses.nbytes + r.trace.states.nbytes) / 1e6,
    }  # fmt: skip


COLUMNS = (
    f"{'row':<14} {'robots':>6} {'status':>8} {'sim s':>6} {'docked':>6} {'setup s':>7} "
    f"{'(cpu)':>6} "
    f"{'wall s':>7} {'RTF':>6} {'cpu s':>7} {'cpu RTF':>7} {'us/r/s':>6} {'step ms':>8} "
    f"{'bare ms':>8} {'ratio':>5} {'peak MB':>7} {'trace MB':>8}"
)


def line(f: dict[str, object]) -> str:
    """One table row of ``measure``'s figures."""
    sim, wall, cpu = float(f["sim"]), float(f["wall"]), float(f["cpu"])  # type: ignore[arg-type]
    robots = int(f["robots"])  # type: ignore[call-overload]
    per = cpu / robots / sim * 1e6
    step, bare = float(f["step_ms"]), float(f["bare_ms"])  # type: ignore[arg-type]
    return (
        f"{f['row']:<14} {robots:6d} {f['status']:>8} {sim:6.0f} {f['docked']:6d} "
        f"{f['setup']:7.2f} {f['setup_cpu']:6.2f} {wall:7.2f} {sim / wall:6.1f} {cpu:7.2f} "
        f"{sim / cpu:7.1f} "
        f"{per:6.0f} {step:8.3f} {bare:8.3f} {step / bare:5.2f} {f['peak_mb']:7.0f} "
        f"{float(f['trace_mb']):8.1f}"  # type: ignore[arg-type]
    )


def default_timeout(robots: int) -> float:
    """A row's simulated seconds: long enough to recruit, short enough for big swarms."""
    if robots <= 300:
        return 400.0
    return 100.0 if robots <= 1000 else 40.0 if robots <= 3000 else 20.0


def swarm_row(robots: int, timeout: float, seed: int, approach: str) -> dict[str, object]:
    """One swarm row, set up and run in this process."""
    t0, c0 = time.perf_counter(), time.process_time()
    modules = 30 if robots <= 30 else 40
    cfg = DamConfig(robots=robots, timeout=timeout, approach=approach)
    h = Harness(snake(modules), cfg, seed)
    setup = (time.perf_counter() - t0, time.process_time() - c0)
    return measure("snake", h, robots, modules, setup=setup)


#: The parts of a control tick ``--parts`` times: (label, class, method); the controllers'
#: states are inside their step, the world's steps inside the tick.
PARTS = (
    ("tick (all)", Harness, "_tick"),
    ("world steps", World, "step"),
    ("sensor frame", Sensors, "frame"),
    ("channels deliver", Channels, "deliver"),
    ("controllers (all)", SwarmController, "step"),
    ("  Flocking, Recover", SwarmController, "_flock_and_recover"),
    ("    random blocks", Streams, "_refill"),
    ("  recruits", SwarmController, "_tick_recruit"),
    ("  members' ticks", SwarmController, "_tick_module"),
    ("  members' bus", SwarmController, "_on_bus"),
    ("metrics sample", Metrics, "sample"),
    ("metrics counts", Metrics, "count_states"),
    ("metrics distance", Metrics, "count_distance"),
)


def parts_row(robots: int, timeout: float, seed: int, approach: str) -> None:
    """The swarm row's run with each part of ``PARTS`` timed (thread CPU clock), per tick."""
    spent = dict.fromkeys((label for label, _, _ in PARTS), 0.0)

    def timed(label: str, fn: Callable[..., Any]) -> Callable[..., Any]:
        def run(*args: Any, **kwargs: Any) -> Any:
            t0 = time.thread_time()
            try:
                return fn(*args, **kwargs)
            finally:
                spent[label] += time.thread_time() - t0

        return run

    saved = [(cls, name, getattr(cls, name)) for _, cls, name in PARTS]
    for label, cls, name in PARTS:
        setattr(cls, name, timed(label, getattr(cls, name)))
    try:
        modules = 30 if robots <= 30 else 40
        cfg = DamConfig(robots=robots, timeout=timeout, approach=approach)
        h = Harness(snake(modules), cfg, seed)
        h.run()
    finally:
        for cls, name, fn in saved:
            setattr(cls, name, fn)
    ticks = h.world.steps // round(cfg.control_period / cfg.dt)
    whole = spent["tick (all)"]
    print(f"{robots} robots, {ticks} ticks: CPU us per tick (thread clock) and share of the tick")
    for label, _, _ in PARTS:
        print(f"  {label:<20} {spent[label] / ticks * 1e6:8.1f} {spent[label] / whole:6.1%}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--robots", type=int, nargs="*", default=[30, 300, 1000, 3000, 10000])
    ap.add_argument("--timeout", type=float, default=0.0, help="simulated s (0: by size)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--approach", default="se2")
    ap.add_argument("--gear", type=int, nargs="*", default=[], metavar="DEPTH",
                    help="gear rows: 0 from the seed, DEPTH from its first DEPTH levels")
    ap.add_argument("--gear-timeout", type=float, default=100.0)
    ap.add_argument("--progress", type=float, default=0.0, metavar="S",
                    help="gear rows: print sim time, docked, wall and cpu every S sim seconds")
    ap.add_argument("--parts", type=int, default=0, metavar="N",
                    help="time the parts of the control tick at N robots (thread CPU clock)")
    ap.add_argument("--no-overlap", action="store_true",
                    help="no second thread in the world's step nor in the sensor frame (the "
                         "same run, bit for bit)")
    ap.add_argument("--no-frame-threads", action="store_true",
                    help="no second thread in the sensor frame only")
    ap.add_argument("--compiled", action="store_true",
                    help="each row's process acts as a sweep worker: it loads the compiled "
                         "kernels in the run's setup (counted there) and uses them at any size")
    ap.add_argument("--one", type=int, default=0, help=argparse.SUPPRESS)  # a child's row
    args = ap.parse_args()
    sim_world.OVERLAP = not args.no_overlap
    sensing.FRAME_THREADS = not (args.no_overlap or args.no_frame_threads)
    if args.compiled:
        compiled.many_runs()
    if args.parts:
        parts_row(args.parts, args.timeout or default_timeout(args.parts), args.seed,
                  args.approach)  # fmt: skip
        return
    if args.one:
        timeout = args.timeout or default_timeout(args.one)
        print(json.dumps(swarm_row(args.one, timeout, args.seed, args.approach)))
        return
    print(COLUMNS, flush=True)
    for n in args.robots:
        child = [sys.executable, __file__, "--one", str(n), "--seed", str(args.seed),
                 "--approach", args.approach, "--timeout", str(args.timeout),
                 *(["--no-overlap"] if args.no_overlap else []),
                 *(["--no-frame-threads"] if args.no_frame_threads else []),
                 *(["--compiled"] if args.compiled else [])]  # fmt: skip
        out = subprocess.run(child, check=True, capture_output=True, text=True).stdout
        print(line(json.loads(out.splitlines()[-1])), flush=True)
    if args.gear:
        gear = compile_file(GEAR)
        cfg = DamConfig(timeout=args.gear_timeout, approach=args.approach)
        for depth in args.gear:
            t0, c0 = time.perf_counter(), time.process_time()
            source = gear_levels(depth) if depth else None
            h = Harness(gear, cfg, args.seed, source=source)
            label = f"gear from {len(source)}" if source else "gear"
            setup = (time.perf_counter() - t0, time.process_time() - c0)
            print(line(measure(label, h, h.n, len(gear), args.progress, setup)), flush=True)


if __name__ == "__main__":
    main()
