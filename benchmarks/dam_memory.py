"""What a long DAM run keeps in memory, container by container, as simulated time goes on.

Runs one imported block (``blockS``: S x S modules of ``#``, seed at the centre, as
``benchmarks/dam_scale.py`` makes them) or a shipped organism with the defaults, and at each
``--at`` time (and at the end) prints the process' resident memory and the bytes held by each
container that could grow with the run: the members' organism maps and beacon points, their
holds, branches and sessions, the recruits and their beacon fixes, the planned approach
paths, the event log, the trace rows and the scalar series. Then the growth per simulated
second between the first and the last mark, and the trace's bytes per robot per sample.
Sizes are ``sys.getsizeof`` summed over each container's contents (each object counted once;
numpy arrays by their buffers), so a container's figure is what it keeps alive by itself.

    python benchmarks/dam_memory.py [--organism block30] [--timeout 700] [--at 200 400]
        [--seed 0]
"""

from __future__ import annotations

import argparse
import resource
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from dam_scale import organism

from shapec.formers.dam.config import DamConfig
from shapec.formers.dam.harness import Harness
from shapec.formers.dam.member_map import Facts, MemberMap


def deep_size(obj: Any, seen: set[int]) -> int:
    """Bytes ``obj`` keeps: itself and its contents (containers, dataclass fields), each
    object once (``seen``); a numpy array by its own buffer (a view adds its header only)."""
    if id(obj) in seen:
        return 0
    seen.add(id(obj))
    if isinstance(obj, np.ndarray):
        return sys.getsizeof(obj)  # numpy counts the buffer of an array that owns it
    size = sys.getsizeof(obj)
    if isinstance(obj, dict):
        size += sum(deep_size(k, seen) + deep_size(v, seen) for k, v in obj.items())
    elif isinstance(obj, (list, tuple, set, frozenset)):
        size += sum(deep_size(v, seen) for v in obj)
    elif hasattr(obj, "__dataclass_fields__"):
        size += sum(deep_size(getattr(obj, f), seen) for f in obj.__dataclass_fields__)
    elif isinstance(obj, (MemberMap, Facts)):  # slotted: the facts shared, counted once
        size += sum(deep_size(getattr(obj, f), seen) for f in _slots(type(obj)))
    return size


def _slots(cls: type) -> list[str]:
    return [f for c in cls.__mro__ for f in getattr(c, "__slots__", ())]


def resident_mb() -> float:
    """The process' resident memory now [MB] (VmRSS)."""
    for line in Path("/proc/self/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            return int(line.split()[1]) / 1024
    return float("nan")


def containers(h: Harness) -> dict[str, int]:
    """Bytes per container of a running harness (shared objects counted in the first)."""
    seen: set[int] = set()
    brains = list(h.ctrl.modules.values())
    m = h.metrics

    def over(get: Callable[[Any], Any]) -> int:
        return sum(deep_size(get(b), seen) for b in brains)

    rows = m._poses.array(), m._states.array()
    return {
        "trace rows (poses, states)": sum(r.nbytes for r in rows),
        "members' organism maps": over(lambda b: b.members),
        "members' beacon points": over(lambda b: b._points),
        "members' holds": over(lambda b: b.holds),
        "members' branches": over(lambda b: b.branch),
        "members' sessions": over(lambda b: b.sessions),
        "recruits (brains)": deep_size(h.ctrl.recruits, seen),
        "beacon fixes": deep_size(h.ctrl.fixes, seen),
        "robot planners": deep_size(h.ctrl.robot_planners, seen),
        "give-ups": deep_size(h.ctrl.give_ups, seen),
        "approach paths": deep_size(m.approach_paths, seen),
        "event log": deep_size(h.events, seen),
        "series, targets, times": sum(deep_size(x, seen) for x in (m.series, m._targets, m.times)),
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--organism", default="block30")
    ap.add_argument("--timeout", type=float, default=700.0, help="simulated s (0: the limit)")
    ap.add_argument("--at", type=float, nargs="+", default=[200.0, 400.0])
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()
    h = Harness(organism(args.organism), DamConfig(timeout=args.timeout), args.seed)
    print(f"{args.organism}: {h.n} robots, limit {h.cfg.timeout:.0f} s, seed {args.seed}")
    marks = sorted(args.at)
    taken: list[tuple[float, float, dict[str, int]]] = []

    def show(t: float) -> None:
        got = containers(h)
        taken.append((t, resident_mb(), got))
        runs = [b.members.runs() for b in h.ctrl.modules.values()]
        print(f"t {t:7.0f} s  docked {len(h.ctrl.modules):5}  resident {taken[-1][1]:7.0f} MB"
              f"  map runs a member: mean {np.mean(runs):.1f}, max {max(runs)}")  # fmt: skip
        for name, size in got.items():
            print(f"    {name:<28} {size / 1e6:9.2f} MB")

    def progress(t: float, _docked: int) -> None:
        if marks and t >= marks[0]:
            marks.pop(0)
            show(t)

    c0 = time.process_time()
    r = h.run(progress)
    show(r.sim_time)
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    print(f"{r.status} at {r.sim_time:.1f} s, {time.process_time() - c0:.0f} s CPU, "
          f"peak {peak:.0f} MB")  # fmt: skip
    (t0, rss0, a), (t1, rss1, b) = taken[0], taken[-1]
    span = max(t1 - t0, 1e-9)
    print(f"growth {t0:.0f} -> {t1:.0f} s, KB per simulated s: resident "
          f"{(rss1 - rss0) * 1024 / span:.1f}")  # fmt: skip
    for name in a:
        print(f"    {name:<28} {(b[name] - a[name]) / 1e3 / span:9.2f}")
    samples = len(h.metrics.times)
    print(f"trace: {samples} samples, {b['trace rows (poses, states)'] / (samples * h.n):.1f} "
          "bytes a robot a sample")  # fmt: skip


if __name__ == "__main__":
    main()
