"""The thesis' statistics files: per robot and per organism, as JSON and CSV, plus a summary.

Per robot: position, angle, ID, organism ID, distance in total / in Flocking / recruiting, time
in Flocking / recruiting. Per organism: name, recruit attempts (successful + failed), redundant
recruits, summed Flocking and recruiting times, total time. Several organisms add each robot's
organism and module id in it, one row an organism (``organisms.csv``) and the event log
(``events.csv``, naming each event's organism); drop faults add when a robot dropped out, the
repairs and their mean time, and the event log (``dropped``, ``vacancy``, ``repaired``). Every
file is written atomically into the run's own new folder.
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


#: Several organisms: which organism a docked robot is in, and its module id there.
GROUP_FIELDS = ("organism", "organism_module_id")
#: Drop faults: when a robot lost its docking units (empty: never).
DROP_FIELDS = ("dropped_at_s",)
EVENT_FIELDS = ("time_s", "kind", "organism", "robot", "level", "text")
ORGANISMS_FIELDS = ("name", "status", "time_formed_s", "modules", "modules_docked", "recruits",
                    "recruit_attempts", "seed_cell")  # fmt: skip


def robot_rows(result: DamResult) -> tuple[list[dict[str, Any]], tuple[str, ...]]:
    """The per-robot rows and their columns: the thesis' own, plus each robot's organism and
    module id in it (several organisms) and when it dropped out (drop faults)."""
    rows = [dict(r) for r in result.robot_stats]
    fields = ROBOT_FIELDS
    parts = result.trace.organisms
    if parts:
        fields += GROUP_FIELDS
        for r in rows:
            part = next((p for p in parts if p.first <= r["organism_id"] < p.end), None)
            r["organism"] = part.name if part is not None else ""
            r["organism_module_id"] = r["organism_id"] - part.first if part is not None else -1
    if result.repairs is not None:
        fields += DROP_FIELDS
        dropped = {e.robot: e.time for e in result.trace.events if e.kind == "dropped"}
        for r in rows:
            r["dropped_at_s"] = dropped.get(r["id"], "")
    return rows, fields


def event_rows(result: DamResult) -> list[dict[str, Any]]:
    """Every event of the run in time order, with the organism it concerns (by name)."""
    names = [p.name for p in result.trace.organisms]
    return [{"time_s": e.time, "kind": e.kind, "robot": "" if e.robot is None else e.robot,
             "organism": names[e.organism] if e.organism is not None else "",
             "level": e.level, "text": e.text}
            for e in sorted(result.trace.events, key=lambda e: e.time)]  # fmt: skip


def organism_row(result: DamResult) -> dict[str, Any]:
    """The thesis' per-organism statistics, plus what self-repair did (drop faults)."""
    org = dict(result.organism_stats)
    if result.repairs is not None:
        dropped = (result.fault_counts or {}).get("dropped_modules", ())
        org["dropped_modules"] = len(dropped) if isinstance(dropped, list | tuple) else dropped
        org["repairs"] = len(result.repairs)
        org["repair_time_s"] = (round(sum(result.repairs) / len(result.repairs), 6)
                                if result.repairs else None)  # fmt: skip
    return org


def write_stats(result: DamResult, out: Path, summary_obj: dict[str, Any]) -> list[Path]:
    """Write robots.{json,csv}, organism.{json,csv} and summary.json into ``out``; with
    several organisms also organisms.csv (one row each), and with several organisms or drop
    faults events.csv (every event, naming its organism)."""
    org = organism_row(result)
    robots, fields = robot_rows(result)
    files = {
        "robots.json": json.dumps(robots, indent=2) + "\n",
        "robots.csv": _csv(robots, fields),
        "organism.json": json.dumps(org, indent=2) + "\n",
        "organism.csv": _csv([org], tuple(org)),
        "summary.json": json.dumps(summary_obj, indent=2) + "\n",
    }
    if result.organisms:
        files["organisms.csv"] = _csv([{**o, "seed_cell": " ".join(map(str, o["seed_cell"]))}
                                       for o in result.organisms], ORGANISMS_FIELDS)  # fmt: skip
    if result.trace.organisms or result.repairs is not None:
        files["events.csv"] = _csv(event_rows(result), EVENT_FIELDS)
    paths = []
    for name, text in files.items():
        path = out / name
        atomic_write_text(path, text)
        paths.append(path)
    return paths
