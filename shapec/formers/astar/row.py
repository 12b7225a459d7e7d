"""The A* former's columns in a sweep table (``formers.registry``: ``Entry.row``)."""

from __future__ import annotations

from typing import Any

from shapec.formers.base import FormResult


def sweep_row(result: FormResult) -> dict[str, Any]:
    """Robots used, planning time, the plan's measures, and the execution's when there is one
    (``executed_X`` becomes ``X``; its status is ``exec_status``)."""
    s = result.statistics
    out: dict[str, Any] = {"robots_used": s["robots"], "wall_plan_time_s": s.get("plan_time_s")}
    for key in ("expansions", "generated", "cost", "moves", "steps", "makespan", "sum_of_costs",
                "lower_bound_soc", "lower_bound_makespan", "max_robot_travel",
                "robots_never_moved"):  # fmt: skip
        out[key] = s.get(key)
    for key, value in s.items():
        if key.startswith("executed_"):
            out[key.removeprefix("executed_")] = value
    if "executed_status" in s:
        out["exec_status"] = s["executed_status"]
        out.pop("status", None)
    return out
