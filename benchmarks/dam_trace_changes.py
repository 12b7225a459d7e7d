"""How much of a DAM run's trace a change-only store would keep: per sample, only the robots
whose pose (float32, compared bit for bit) or state changed since the sample before.

Runs one organism (``blockS`` as ``benchmarks/dam_scale.py`` makes them, or a shipped one)
with the defaults, then counts over the trace: the bytes of the trace as it is (13 a robot a
sample), and of a store that keeps each changed robot's id, pose and state (17 bytes) plus the
first sample whole, and the share of robot-samples that are docked modules that did not move.

    python benchmarks/dam_trace_changes.py [--organism block30] [--timeout 700] [--seed 0]
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from dam_scale import organism

from shapec.formers.dam.config import DamConfig
from shapec.formers.dam.harness import Harness

#: A changed robot in a change-only store: int32 id, three float32, an int8 state.
CHANGED_BYTES = 4 + 12 + 1


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--organism", default="block30")
    ap.add_argument("--timeout", type=float, default=700.0, help="simulated s (0: the limit)")
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()
    h = Harness(organism(args.organism), DamConfig(timeout=args.timeout), args.seed)
    r = h.run()
    poses, states = r.trace.poses, r.trace.states
    steps, n = states.shape
    bits = poses.view(np.uint32)  # bit for bit: -0.0 and NaN kept as they are
    changed = (bits[1:] != bits[:-1]).any(axis=2) | (states[1:] != states[:-1])
    kept = int(changed.sum()) * CHANGED_BYTES + n * 13
    names = r.trace.state_names
    docked = np.isin(states[1:], [names.index(s) for s in names if s in _DOCKED])
    still_docked = float((docked & ~changed).sum()) / max(1, changed.size)
    print(f"{args.organism}: {n} robots, {steps} samples, {r.status} at {r.sim_time:.1f} s, "
          f"{len(h.ctrl.modules)} docked")  # fmt: skip
    print(f"trace as it is: {poses.nbytes + states.nbytes:,} bytes (13 a robot a sample)")
    print(
        f"change-only store: {kept:,} bytes ({kept / (poses.nbytes + states.nbytes):.1%}); "
        f"{changed.mean():.1%} of robot-samples changed, {still_docked:.1%} docked and still"
    )


#: The states of a docked module (the trace's state names).
_DOCKED = ("InOrganism", "Recruitment", "Disassembly")


if __name__ == "__main__":
    main()
