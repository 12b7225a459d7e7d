"""The thesis' statistics files: per robot and per organism, as JSON and CSV, plus a summary.

Per robot: position, angle, ID, organism ID, distance in total / in Flocking / recruiting, time
in Flocking / recruiting. Per organism: name, recruit attempts (successful + failed), redundant
recruits, summed Flocking and recruiting times, total time. Every file is written atomically
into the run's own new folder.
"""

from __future__ import annotations

import csv
import io
import json
from pathlib import Path
from typing import Any

from shapec.formers.base import Verdict
from shapec.formers.dam.metrics import DamResult
from shapec.runs import atomic_write_text

ROBOT_FIELDS = (
    "id", "x", "y", "angle_deg", "organism_id", "state", "distance_m", "distance_flocking_m",
    "distance_recruiting_m", "time_flocking_s", "time_recruiting_s",
)  # fmt: skip


def summary(
    result: DamResult, validation: Verdict, recording: str | None, wall_s: float
) -> dict[str, Any]:
    """The ``--json`` summary (keys as issue 5 lists them, plus a few more)."""
    dists = [r["distance_m"] for r in result.robot_stats]
    mean_m = sum(dists) / len(dists) if dists else 0.0
    org = result.organism_stats
    cells = set(result.organism.cells())
    return {
        "status": result.status,
        "algo": "dam",
        "organism": result.organism.name,
        "robots": result.robots,
        "seed": result.seed,
        "sim_time_s": round(result.sim_time, 6),
        "wall_s": round(wall_s, 4),
        "recruit_attempts": org["recruit_attempts"],
        "redundant_recruits": org["redundant_recruits"],
        "mean_distance": round(mean_m, 6),  # metres per robot (robot side 10 cm), as the thesis
        "mean_distance_sizes": round(mean_m / result.config.robot_size_m, 6),
        "valid": validation.valid,
        "problems": list(validation.problems),
        "final_cells": [list(c) for c in result.final_cells],
        "modules_docked": sum(1 for c in result.final_cells if c in cells),
        # not formed: each module never docked, what blocked it (docs/dam.md, "A time-out ...")
        "undocked": [u.to_json() for u in result.undocked],
        "recording": recording,
        "recruit": result.config.recruit,
        "approach": result.config.approach,
        "arena": [result.trace.arena[0], result.trace.arena[1]],
        "max_overlap": round(result.max_overlap, 6),
        "kept_modules": result.kept if result.source is not None else None,
        "reason": result.reason or None,  # why an infeasible run could not finish
        "lock_avoidance": result.config.lock_avoidance,
        "faults": result.faults.describe() if result.faults is not None else "",
        "fault_counts": result.fault_counts,
    }


def _csv(rows: list[dict[str, Any]], fields: tuple[str, ...]) -> str:
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=list(fields), lineterminator="\n")
    w.writeheader()
    for r in rows:
        w.writerow({k: r[k] for k in fields})
    return buf.getvalue()


def write_stats(result: DamResult, out: Path, summary_obj: dict[str, Any]) -> list[Path]:
    """Write robots.{json,csv}, organism.{json,csv} and summary.json into ``out``."""
    org = result.organism_stats
    files = {
        "robots.json": json.dumps(result.robot_stats, indent=2) + "\n",
        "robots.csv": _csv(result.robot_stats, ROBOT_FIELDS),
        "organism.json": json.dumps(org, indent=2) + "\n",
        "organism.csv": _csv([org], tuple(org)),
        "summary.json": json.dumps(summary_obj, indent=2) + "\n",
    }
    paths = []
    for name, text in files.items():
        path = out / name
        atomic_write_text(path, text)
        paths.append(path)
    return paths
