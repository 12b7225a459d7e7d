"""What the memory rule's figures measure: peak memory of DAM runs with and without recording.

Runs ``shapec form ORGANISM --robots N --timeout S --json --quiet`` as a child process, once
with ``--no-record`` and once recording, for every case, and prints each child's peak
resident memory (``ru_maxrss`` of that child alone, from ``os.wait4``), the samples its trace
took and what ``shapec.formers.dam.fit.run_bytes`` estimates for it. First the process alone
(snake's 30 robots for 1 s both ways, and the organism's default swarm for 1 s:
``BASE_BYTES``, and the recording's fixed cost, ``RECORD_BASE_BYTES``). Then per swarm size
the trace's bytes a robot a sample (the growth of the unrecorded peak between the shortest
and the longest limit over the samples added: ``TRACE_BYTES``), the recording's (the growth
of the peak with recording minus without: ``RECORD_BYTES``) and the recording's cost all
told at the longest limit. A case runs to its limit only if it does not form first (gear
with thousands of robots forms after 1,600 s at the earliest). The runs sample every control
tick (``--param sample_period=0.1``), so that the trace outgrows the noise of the process'
other peaks in short runs.

    python benchmarks/dam_fit_memory.py [--organism gear] [--case ROBOTS:S,S ...]
        [--seed 0] [--param NAME=VALUE ...]
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
from dataclasses import replace
from pathlib import Path

from shapec.formers.dam.config import DamConfig, apply_params
from shapec.formers.dam.fit import run_bytes, sample_period


def peak_run(args: list[str], out: Path) -> tuple[float, dict]:
    """Run ``shapec form ARGS`` in a child; its peak resident memory [bytes] and JSON."""
    cmd = [sys.executable, "-c", "from shapec.cli.main import run; run()", "form", *args,
           "--json", "--quiet", "--out", str(out)]  # fmt: skip
    with subprocess.Popen(cmd, stdout=subprocess.PIPE, text=True) as child:
        stdout = child.stdout.read() if child.stdout else ""
        _, status, usage = os.wait4(child.pid, 0)
        child.returncode = os.waitstatus_to_exitcode(status)
    if child.returncode not in (0, 1):
        raise SystemExit(f"{' '.join(cmd)}: exit {child.returncode}")
    return usage.ru_maxrss * 1024.0, json.loads(stdout)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--organism", default="gear")
    ap.add_argument("--case", nargs="*", default=["2000:200,800", "10000:20,60"],
                    help="ROBOTS:LIMIT,LIMIT (simulated s); none: the process alone")  # fmt: skip
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--param", action="append", default=["sample_period=0.1"],
                    help="NAME=VALUE for every run (default sample_period=0.1: a sample every "
                    "control tick, so that the trace outgrows the process' noise in short "
                    "runs)")  # fmt: skip
    args = ap.parse_args()
    cfg = apply_params(DamConfig(), args.param)
    print(f"{args.organism}, seed {args.seed}, a sample every {sample_period(cfg):g} s "
          f"({' '.join(args.param)})")  # fmt: skip
    print(f"{'robots':>7} {'limit_s':>8} {'sim_s':>8} {'samples':>8} {'record':>6} "
          f"{'peak_MB':>8} {'rule_MB':>8}")  # fmt: skip
    with tempfile.TemporaryDirectory() as tmp:
        base = {r: _row("snake", 0, 1.0, r, [], DamConfig(), Path(tmp))[0] for r in (False, True)}
        fixed = (base[True] - base[False]) / 1e6
        print(f"process alone (snake, 30 robots, 1 s): {base[False] / 1e6:.0f} MB, recorded "
              f"{base[True] / 1e6:.0f} MB: the recording's fixed cost {fixed:.0f} MB")  # fmt: skip
        own = _row(args.organism, 0, 1.0, False, args.param, cfg, Path(tmp), args.seed)[0]
        print(f"process alone ({args.organism}, its default swarm, 1 s): {own / 1e6:.0f} MB")
        for case in args.case:
            robots_text, _, limits = case.partition(":")
            robots = int(robots_text)
            peaks = {
                (limit, record): _row(
                    args.organism, robots, limit, record, args.param, cfg, Path(tmp), args.seed
                )
                for limit in sorted(float(s) for s in limits.split(","))
                for record in (False, True)
            }
            _slopes(robots, peaks)


def _row(
    organism: str,
    robots: int,
    limit: float,
    record: bool,
    params: list[str],
    cfg: DamConfig,
    out: Path,
    seed: int = 0,
) -> tuple[float, int]:
    """One run's peak [bytes] and samples, printed with the rule's estimate beside them."""
    flags = [organism, "--algo", "dam", "--robots", str(robots), "--timeout", f"{limit:g}",
             "--seed", str(seed), *(x for p in params for x in ("--param", p)),
             *([] if record else ["--no-record"])]  # fmt: skip
    peak, stats = peak_run(flags, out)
    sim = float(stats["sim_time_s"])
    samples = round(sim / sample_period(cfg)) + 1
    modules = int(stats["modules_docked"]) + len(stats["undocked"])
    n = int(stats["robots"])
    rule = run_bytes(replace(cfg, timeout=limit), n, modules, record=record)
    print(f"{n:>7} {limit:>8g} {sim:>8.1f} {samples:>8} {'yes' if record else 'no':>6} "
          f"{peak / 1e6:>8.0f} {rule / 1e6:>8.0f}", flush=True)  # fmt: skip
    return peak, samples


def _slopes(robots: int, peaks: dict[tuple[float, bool], tuple[float, int]]) -> None:
    """The trace's and the recording's bytes a robot a sample, between one swarm's shortest
    and longest limit, and what the recording costs at the longest all told."""
    short, long = min(limit for limit, _ in peaks), max(limit for limit, _ in peaks)
    (bare0, s0), (bare1, s1) = peaks[(short, False)], peaks[(long, False)]
    (rec0, _), (rec1, _) = peaks[(short, True)], peaks[(long, True)]
    added = robots * (s1 - s0)
    print(f"{robots:>7} robots, {short:g} -> {long:g} s: trace {(bare1 - bare0) / added:.1f} "
          f"bytes a robot a sample, recording {((rec1 - bare1) - (rec0 - bare0)) / added:.1f} "
          f"more; at {long:g} s the recording all told {(rec1 - bare1) / (robots * s1):.1f}, "
          f"the run without it {bare1 / robots / 1e3:.1f} KB a robot")  # fmt: skip


if __name__ == "__main__":
    main()
