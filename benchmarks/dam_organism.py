"""What a big organism costs a DAM control tick, window by window of one run.

One seeded run (the defaults) of gear, an imported block (``block40``, ``block50``: a side x
side block of ``#`` through ``shapec import``, the seed at the centre) or any organism
``benchmarks/dam_scale.py`` knows, with each part of the control tick timed on the thread's CPU
clock: the world's steps, the sensor frame, the channels, and in the controllers Flocking and
Recover, the free robots' messages, the recruits (their lattice planner, the checks of the path
ahead and of the docking slot, the query without the sensed robots) and the members (their
ticks, the sessions' beacons within them, and their bus frames); the metrics. For each window
of simulated time (``--windows 300 900``: [0, 300), [300, 900), [900, end)) it prints the
modules docked at its ends, the CPU milliseconds a tick and each part's share of the tick.
The timers cost a few percent of the run; the run itself is the same as without them (they
only wrap the methods). ``--timeout S`` stops the run at S simulated seconds.

    python benchmarks/dam_organism.py [--organism gear] [--windows 300 900] [--seed 0]
        [--timeout S]
"""

from __future__ import annotations

import argparse
import dataclasses
import time
from collections.abc import Callable
from typing import Any

from dam_scale import organism

from shapec.formers.dam.brain import ModuleBrain
from shapec.formers.dam.channels import Bus, SwarmChannel
from shapec.formers.dam.config import DamConfig
from shapec.formers.dam.controller import SwarmController
from shapec.formers.dam.drive_in import DockingApproach
from shapec.formers.dam.harness import Harness
from shapec.formers.dam.metrics import Metrics
from shapec.formers.dam.planned import PlannedApproach
from shapec.formers.dam.recruit_sensing import RecruitSensing
from shapec.formers.dam.sensors import Sensors
from shapec.sim.lattice_approach import LatticePlanner
from shapec.sim.world import World

#: (label, class, method): the tick first; indented labels are parts of the one above.
PARTS: tuple[tuple[str, type, str], ...] = (
    ("tick (all)", Harness, "_tick"),
    ("world steps", World, "step"),
    ("sensor frame", Sensors, "frame"),
    ("swarm channel", SwarmChannel, "deliver"),
    ("bus", Bus, "deliver"),
    ("controllers (all)", SwarmController, "step"),
    ("  Flocking, Recover", SwarmController, "_flock_and_recover"),
    ("  free robots heard", SwarmController, "_on_swarm"),
    ("  recruits", SwarmController, "_tick_recruit"),
    ("    lattice planner", LatticePlanner, "solve"),
    ("    path ahead", RecruitSensing, "_blocked_ahead"),
    ("    docking slot", DockingApproach, "_robot_in_slot"),
    ("    without robots", PlannedApproach, "_robots_in_the_way"),
    ("  members' ticks", SwarmController, "_tick_members"),
    ("    sessions", ModuleBrain, "tick"),
    ("  members' bus", SwarmController, "_members_bus"),
    ("metrics", Metrics, "count_states"),
    ("metrics distance", Metrics, "count_distance"),
    ("metrics sample", Metrics, "sample"),
)


class Timers:
    """Thread CPU time spent in each part since the last ``take`` (a part that calls itself,
    as the members' bus does for early frames, is timed once)."""

    def __init__(self) -> None:
        self.spent: dict[str, float] = {}
        self._inside: set[str] = set()

    def wrap(self, label: str, fn: Callable[..., Any]) -> Callable[..., Any]:
        spent, inside = self.spent, self._inside

        def run(*args: Any, **kwargs: Any) -> Any:
            if label in inside:
                return fn(*args, **kwargs)
            inside.add(label)
            t0 = time.thread_time()
            try:
                return fn(*args, **kwargs)
            finally:
                spent[label] = spent.get(label, 0.0) + time.thread_time() - t0
                inside.discard(label)

        return run

    def take(self) -> dict[str, float]:
        out = dict(self.spent)
        self.spent.clear()
        return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--organism", default="gear")
    ap.add_argument("--windows", type=float, nargs="*", default=[300.0, 900.0])
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--timeout", type=float, default=0.0, help="simulated s (0: the default)")
    args = ap.parse_args()
    timers = Timers()
    saved = [(cls, name, getattr(cls, name)) for _, cls, name in PARTS]
    for label, cls, name in PARTS:
        setattr(cls, name, timers.wrap(label, getattr(cls, name)))
    cfg = DamConfig()
    if args.timeout:
        cfg = dataclasses.replace(cfg, timeout=args.timeout)
    h = Harness(organism(args.organism), cfg, args.seed)
    bounds = sorted(args.windows)
    window = {"k": 0, "ticks": 0, "t0": 0.0, "docked": 0}
    print(f"{args.organism}, seed {args.seed}, {h.n} robots: CPU ms a tick (thread clock) "
          "and share of the tick, by window of simulated time", flush=True)  # fmt: skip

    def report(t: float) -> None:
        spent = timers.take()
        ticks = max(window["ticks"], 1)
        whole = spent.get(PARTS[0][0], 0.0) or 1e-9
        docked = int(h.world.docked().sum())
        print(f"[{window['t0']:.0f}, {t:.0f}) s: {window['ticks']} ticks, modules docked "
              f"{window['docked']} -> {docked}, {whole / ticks * 1e3:.2f} ms a tick",
              flush=True)  # fmt: skip
        for label, _, _ in PARTS:
            got = spent.get(label, 0.0)
            print(f"  {label:<22} {got / ticks * 1e3:7.3f} ms {got / whole:6.1%}", flush=True)

    tick = Harness._tick

    def windowed(self: Harness, t: float, k: int, substeps: int) -> None:
        w = sum(1 for b in bounds if t >= b)
        if w != window["k"]:
            report(t)
            window.update(k=w, ticks=0, t0=t, docked=int(self.world.docked().sum()))
        window["ticks"] += 1
        tick(self, t, k, substeps)

    Harness._tick = windowed  # type: ignore[method-assign]
    c0 = time.process_time()
    try:
        result = h.run()
    finally:
        Harness._tick = tick  # type: ignore[method-assign]
        for cls, name, fn in saved:
            setattr(cls, name, fn)
    report(result.sim_time)
    print(f"{result.status} at {result.sim_time:.1f} s simulated, {time.process_time() - c0:.1f} s "
          "CPU (with the timers)", flush=True)  # fmt: skip


if __name__ == "__main__":
    main()
