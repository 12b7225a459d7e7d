"""What the memory rule's figures measure: peak memory of DAM runs with and without recording.

Runs ``shapec form ORGANISM --robots N --timeout S --json --quiet`` as a child process, once
with ``--no-record`` and once recording, for every case, and prints each child's peak resident
memory (``ru_maxrss`` of that child alone, from ``os.wait4``), the samples its trace took and
what ``shapec.formers.dam.fit.run_bytes`` estimates for it. Then, per swarm size, the trace's
bytes a robot a sample (the growth of the ``--no-record`` peak between the shortest and the
longest limit, over the samples added) and the recording's (the peak with recording minus the
peak without, at the longest limit, over its samples): the figures behind ``TRACE_BYTES`` and
``RECORD_BYTES``. A case runs to its limit only if it does not form first: the default gear
with thousands of robots forms after 1,600 s at the earliest.

    python benchmarks/dam_fit_memory.py [--organism gear] [--case ROBOTS:S[,S...] ...]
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

from shapec.compiler.load import compile_file
from shapec.formers.dam.config import DamConfig, apply_params
from shapec.formers.dam.fit import run_bytes
from shapec.shipped import resolve_file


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
    ap.add_argument("--case", nargs="+", default=["2000:200,800", "10000:20,60"],
                    help="ROBOTS:LIMIT[,LIMIT...] (simulated s)")  # fmt: skip
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--param", action="append", default=["sample_period=0.05"],
                    help="NAME=VALUE for every run (default sample_period=0.05: the dt, so "
                    "that the trace outgrows the process' own noise in short runs)")  # fmt: skip
    args = ap.parse_args()
    modules = len(compile_file(resolve_file(Path(args.organism), (".org",))))
    cfg = apply_params(DamConfig(), args.param)
    params = [x for p in args.param for x in ("--param", p)]
    print(f"{args.organism} ({modules} modules), seed {args.seed}, sample_period "
          f"{cfg.sample_period:g} s, params {' '.join(args.param)}")  # fmt: skip
    print(f"{'robots':>7} {'limit_s':>8} {'sim_s':>8} {'samples':>8} {'record':>6} "
          f"{'peak_MB':>8} {'rule_MB':>8}")  # fmt: skip
    with tempfile.TemporaryDirectory() as tmp:
        for case in args.case:
            robots_text, _, limits = case.partition(":")
            robots = int(robots_text)
            peaks: dict[tuple[float, bool], tuple[float, int]] = {}
            for limit in (float(s) for s in limits.split(",")):
                for record in (False, True):
                    flags = [args.organism, "--algo", "dam", "--robots", str(robots),
                             "--timeout", f"{limit:g}", "--seed", str(args.seed), *params,
                             *([] if record else ["--no-record"])]  # fmt: skip
                    peak, stats = peak_run(flags, Path(tmp))
                    sim = float(stats["sim_time_s"])
                    samples = round(sim / cfg.sample_period) + 1
                    peaks[(limit, record)] = (peak, samples)
                    rule = run_bytes(replace(cfg, timeout=limit), robots, modules, record=record)
                    print(f"{robots:>7} {limit:>8g} {sim:>8.1f} {samples:>8} "
                          f"{'yes' if record else 'no':>6} {peak / 1e6:>8.0f} "
                          f"{rule / 1e6:>8.0f}", flush=True)  # fmt: skip
            _slopes(robots, peaks)


def _slopes(robots: int, peaks: dict[tuple[float, bool], tuple[float, int]]) -> None:
    """The trace's and the recording's bytes a robot a sample, from one swarm's peaks."""
    limits = sorted({limit for limit, _ in peaks})
    (short, s0), (long, s1) = peaks[(limits[0], False)], peaks[(limits[-1], False)]
    if s1 > s0:
        trace = (long - short) / (robots * (s1 - s0))
        print(f"{robots:>7} robots: trace {trace:.1f} bytes a robot a sample "
              f"(no-record peak {limits[0]:g} -> {limits[-1]:g} s)")  # fmt: skip
    recorded, samples = peaks[(limits[-1], True)]
    print(f"{robots:>7} robots: recording {(recorded - long) / (robots * samples):.1f} bytes "
          f"a robot a sample (peak with minus without, {limits[-1]:g} s); no-record peak "
          f"{long / robots / 1e3:.1f} KB a robot at {limits[-1]:g} s")  # fmt: skip


if __name__ == "__main__":
    main()
