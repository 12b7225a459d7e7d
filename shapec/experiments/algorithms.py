"""The algorithms a sweep can run: name -> lazily imported run function, options, statistics.

A run function has the signature ``fn(run: RunSpec, ctx: RunContext) -> Mapping[str, object]``
and is named here as a ``"module:function"`` string, so worker processes import a former only
when they run it. Its mapping must hold ``status`` (the former's own status word) and may hold
``completed`` (bool; default: status is one of ``SUCCESS``), ``recording`` (a path) and any
scalar statistics. Statistics named in ``stats`` get their own column in the results table;
others go to its ``extra`` JSON column. Names starting with ``wall_`` are wall-clock figures
(planning time, ...): they differ between machines and are left out of row equality.
"""

from __future__ import annotations

from dataclasses import dataclass

#: Former status words that count as "the organism was formed".
SUCCESS: frozenset[str] = frozenset({"formed", "exact", "optimal", "solved", "success", "ok"})


@dataclass(frozen=True)
class Algorithm:
    """One entry of the registry."""

    name: str
    runner: str  # "module:function"
    options: frozenset[str] | None  # accepted option names (None: any)
    stats: tuple[str, ...]  # statistics with their own column, in order
    description: str = ""


_PLACEMENT = frozenset({"start", "seed_at", "at", "rotate", "from", "from_at"})

ALGORITHMS: dict[str, Algorithm] = {
    "dam": Algorithm(
        name="dam",
        runner="shapec.experiments.adapters:run_dam",
        options=frozenset({"recruit", "approach", "timeout", "lock_avoidance", "params", "faults"})
        | _PLACEMENT,
        stats=(
            "sim_time_s",
            "recruit_attempts",
            "redundant_recruits",
            "mean_distance",
            "min_distance",
            "max_distance",
            "valid",
            "wall_s",
        ),
        description="Distributed Autonomous Morphogenesis in the pymunk world",
    ),
    "astar": Algorithm(
        name="astar",
        runner="shapec.experiments.adapters:run_astar",
        options=frozenset(
            {
                "planner",
                "heuristic",
                "timeout",
                "execute",
                "arena",
                "dam_starts",
                "recruit",
                "approach",
                "params",
            }
        )
        | _PLACEMENT,
        stats=(
            "expansions",
            "cost",
            "moves",
            "makespan",
            "sum_of_costs",
            "lower_bound_soc",
            "lower_bound_makespan",
            "max_robot_travel",
            "robots_never_moved",
            "valid",
            "sim_time_s",
            "mean_distance",
            "min_distance",
            "max_distance",
            "max_overlap",
            "wall_plan_time_s",
        ),
        description="grid A* (joint thesis planner or scalable); execute=true runs the plan "
        "in the pymunk world",
    ),
}


def lookup(name: str) -> Algorithm | None:
    """The registered algorithm called ``name``, or None."""
    return ALGORITHMS.get(name)
