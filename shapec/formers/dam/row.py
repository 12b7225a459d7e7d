"""The DAM former's columns in a sweep table (``formers.registry``: ``Entry.row``)."""

from __future__ import annotations

from typing import Any

from shapec.formers.base import FormResult


def sweep_row(result: FormResult) -> dict[str, Any]:
    """Robots used, formation time, recruit attempts, distances (m), overlap, wall time."""
    s = result.statistics
    dists = [r["distance_m"] for r in result.native.robot_stats]
    keys = ("sim_time_s", "recruit_attempts", "redundant_recruits", "mean_distance",
            "max_overlap")  # fmt: skip
    return {
        "robots_used": s["robots"], **{k: s[k] for k in keys},
        "min_distance": min(dists) if dists else None,
        "max_distance": max(dists) if dists else None, "wall_s": s["wall_s"],
    }  # fmt: skip
