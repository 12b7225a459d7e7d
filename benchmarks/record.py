"""Recording cost: a 30-robot 400 s DAM run with and without writing its ``.rrd`` recording.

The run is the DAM former on a 30-module snake (so the swarm keeps recruiting for the whole
400 s, as in ``dam_speed.py``). Figures: the run's wall time, the recorder's wall time on the
finished trace (``record_run``, rerun already imported), the one-time cost of importing rerun
in a fresh process (what ``shapec form`` pays on top when it records), the extra wall time as
a share of the run (target: at most 25%), and the file size per robot-second of simulation.

    python benchmarks/record.py [--robots 30] [--timeout 400] [--modules 30] [--seed 0]
                                [--repeat 3] [--sample-period S]
"""

from __future__ import annotations

import argparse
import dataclasses
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from shapec.compiler.ir import build
from shapec.dsl.tree import TreeNode
from shapec.formers.dam.config import DamConfig
from shapec.formers.dam.harness import Harness
from shapec.record import record_run
from shapec.trace import RunInfo

TARGET = 0.25


def snake(k: int):
    """A straight chain of ``k`` modules (seed, then one module after another)."""
    node = TreeNode()
    for _ in range(k - 2):
        node = TreeNode((("M", node),))
    return build(f"snake{k}", TreeNode((("R", node),)))


def rerun_import_seconds() -> float:
    """Wall seconds to import rerun in a fresh interpreter (median of three)."""
    code = "import time; t = time.perf_counter(); import rerun; print(time.perf_counter() - t)"
    runs = [
        float(subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                             check=True).stdout)
        for _ in range(3)
    ]  # fmt: skip
    return statistics.median(runs)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--robots", type=int, default=30)
    ap.add_argument("--timeout", type=float, default=400.0)
    ap.add_argument("--modules", type=int, default=30)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--sample-period", type=float, default=None,
                    help="trace sampling [s] (default: DamConfig's)")  # fmt: skip
    args = ap.parse_args()

    cfg = DamConfig(robots=args.robots, timeout=args.timeout)
    if args.sample_period is not None:
        cfg = dataclasses.replace(cfg, sample_period=args.sample_period)
    org = snake(args.modules)
    run_walls, result = [], None
    for _ in range(args.repeat):
        t0 = time.perf_counter()
        result = Harness(org, cfg, args.seed).run()
        run_walls.append(time.perf_counter() - t0)
    assert result is not None
    trace = result.trace
    info = RunInfo("dam", org.name, args.seed, cfg.as_dict(), statistics=result.organism_stats)
    rec_walls, size = [], 0
    with tempfile.TemporaryDirectory() as tmp:
        for k in range(max(5, args.repeat)):  # cheap next to the run: more repeats, less noise
            out = Path(tmp) / f"run{k}.rrd"
            t0 = time.perf_counter()
            record_run(trace, info, out)
            rec_walls.append(time.perf_counter() - t0)
            size = out.stat().st_size
    run_wall, rec_wall = statistics.median(run_walls), statistics.median(rec_walls)
    import_s = rerun_import_seconds()
    robot_seconds = args.robots * result.sim_time
    samples, robots = trace.states.shape
    period = (trace.times[-1] - trace.times[0]) / max(1, samples - 1)

    print(f"DAM run: {org.name}, {robots} robots, {result.status} at {result.sim_time:.1f} s "
          f"simulated, {samples} trace samples (every {period:.2f} s), "
          f"median of {args.repeat}")  # fmt: skip
    print(f"  run without recording     {run_wall:8.3f} s wall")
    print(f"  record_run on the trace   {rec_wall:8.3f} s wall  (median of {len(rec_walls)}; "
          f"first call {rec_walls[0]:.3f} s)")  # fmt: skip
    print(f"  rerun import, fresh proc. {import_s:8.3f} s wall")
    warm, cold = rec_wall / run_wall, (rec_wall + import_s) / run_wall
    verdict = "meets" if warm <= TARGET else "MISSES"
    print(f"  extra wall time           {100 * warm:7.1f} %  ({verdict} the {TARGET:.0%} target)")
    print(f"  extra incl. rerun import  {100 * cold:7.1f} %  (a one-off per process)")
    print(f"  file size                 {size / 1e6:8.2f} MB  = {size / robot_seconds:.0f} bytes "
          f"per robot-second ({size / (samples * robots):.1f} bytes per robot sample)")  # fmt: skip


if __name__ == "__main__":
    main()
