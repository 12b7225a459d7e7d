"""Several organisms from one swarm: ``shapec form A B ... --algo dam`` per seed, as sweep runs.

Each seed is one run of the sweep spec ``organisms = ["A+B+..."]`` (the sweep's own run
function: the DAM former through the Former protocol, its validator included), run in this
process. Prints, per seed: the run's status, simulated time, swarm size, validity and each
organism's status, time formed and modules docked. Usage:
``python benchmarks/dam_group.py cross tshape hshape --seeds 0-9`` (``--seed-at 'X,Y;X,Y'``
places the seeds, as ``shapec form`` does).
"""

from __future__ import annotations

import argparse
from pathlib import Path

from shapec.experiments.group_report import entries
from shapec.experiments.spec import GROUP_JOIN, expand
from shapec.experiments.spec_file import spec_from_mapping
from shapec.experiments.worker import execute_run


def _seeds(text: str) -> list[int]:
    lo, _, hi = text.partition("-")
    return list(range(int(lo), int(hi or lo) + 1))


def _line(row: dict) -> str:
    if row["status"] != "ok":
        return f"{row['status']}: {row.get('error')}"
    each = "  ".join(
        f"{o['name']} {o['status']} "
        f"{'-' if o['time_formed_s'] is None else format(o['time_formed_s'], '.1f')} s "
        f"{o['modules_docked']}/{o['modules']}"
        for o in entries(row)
    )
    return (f"{row['result']:<8} {row['sim_time_s']:6.1f} s  {row['robots_used']} robots  valid "
            f"{row['valid']}  | {each}  ({row['wall_run_s']:.1f} s wall)")  # fmt: skip


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("organisms", nargs="+")
    parser.add_argument("--seeds", default="0-9")
    parser.add_argument("--seed-at", default="", help="one X,Y per organism, ';' between")
    args = parser.parse_args()
    spec = spec_from_mapping({
        "name": "dam-group", "organisms": [GROUP_JOIN.join(args.organisms)],
        "seeds": _seeds(args.seeds), "algorithms": [{"name": "dam"}],
        "placements": [{"seed_at": args.seed_at}] if args.seed_at else [{}],
    }, source="command line", base=Path.cwd())  # fmt: skip
    formed = 0
    for run in expand(spec):
        row = execute_run(run)
        formed += bool(row.get("completed"))
        print(f"seed {run.seed}: {_line(row)}", flush=True)
    print(f"formed and valid: {formed} of {len(_seeds(args.seeds))}")


if __name__ == "__main__":
    main()
