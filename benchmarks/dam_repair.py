"""Self-repair: ``shapec form ORGANISM --algo dam --fault drop=K`` per seed.

Prints, per seed: status, simulated time, validity, the drops (and how many of the dropped
modules had modules below them), vacancies reported and filled, the modules that left for a
repair (cut off below a dropped module, taken off as a blocking part), the mean time a vacancy
stood open and the wall time. Usage:
``python benchmarks/dam_repair.py lizard --fault drop=3 --seeds 0-9``.
"""

from __future__ import annotations

import argparse
import time
from collections import Counter
from pathlib import Path

from shapec.compiler.load import compile_file
from shapec.formers.dam.config import DamConfig
from shapec.formers.dam.faults import parse_faults
from shapec.formers.dam.harness import Harness
from shapec.formers.dam.validate import validate
from shapec.shipped import resolve_file


def _seeds(text: str) -> list[int]:
    lo, _, hi = text.partition("-")
    return list(range(int(lo), int(hi or lo) + 1))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("organism")
    parser.add_argument("--fault", action="append", default=[])
    parser.add_argument("--seeds", default="0-9")
    args = parser.parse_args()
    org = compile_file(resolve_file(Path(args.organism), (".org",)))
    faults = parse_faults(args.fault)
    formed = 0
    totals: Counter[str] = Counter()
    for seed in _seeds(args.seeds):
        wall0 = time.perf_counter()
        harness = Harness(org, DamConfig(), seed, faults=faults)
        result = harness.run()
        kinds = Counter(e.kind for e in harness.events)
        repairs = result.repairs or ()
        mean = f"{sum(repairs) / len(repairs):.1f}" if repairs else "-"
        ok = result.status == "formed" and validate(result).valid
        formed += ok and len(repairs) == faults.drop
        cut, blocking = result.repair_left or (0, 0)
        inner = sum(1 for e in harness.events if e.kind == "vacancy" and " below it" in e.text)
        totals.update(cut=cut, blocking=blocking, inner=inner)
        print(f"seed {seed}: {result.status:<8} {result.sim_time:6.1f} s  valid "
              f"{validate(result).valid}  drops {kinds['dropped']} ({inner} with modules "
              f"below)  vacancies {kinds['vacancy']}  repairs {len(repairs)}  left: cut off "
              f"{cut}, blocking {blocking} ({kinds['dismantle']} dismantles)  mean repair "
              f"{mean} s  ({time.perf_counter() - wall0:.1f} s wall)", flush=True)  # fmt: skip
    print(f"formed again with every repair: {formed} of {len(_seeds(args.seeds))}; drops with "
          f"modules below {totals['inner']}; modules left: cut off {totals['cut']}, blocking "
          f"{totals['blocking']}")  # fmt: skip


if __name__ == "__main__":
    main()
