"""Independent validator of a DAM run: the organism built, no overlaps, everyone in the arena.

It reads only the result's final lattice cells, the world's overlap and arena records and the
compiled organism, never the controllers' beliefs: a formed run must have exactly the goal
cluster's cells (relative to the seed), connected through the seed; a run that timed out may
hold only goal cells; no two bodies may ever have overlapped beyond the tolerance; every robot
must lie inside the arena; a robot that failed (wheels locked while free) must not be docked.
"""

from __future__ import annotations

from shapec.compiler.goal import goal_cluster
from shapec.formers.base import Verdict
from shapec.formers.dam.metrics import DamResult
from shapec.lattice import connected


def validate(result: DamResult) -> Verdict:
    """Check a finished run; ``problems`` says what is wrong."""
    problems: list[str] = []
    goal = set(goal_cluster(result.organism))
    final = list(result.final_cells)
    cells = set(final)
    if len(cells) != len(final):
        problems.append("two docked robots share a lattice cell")
    if result.status == "formed" and cells != goal:
        missing = sorted(goal - cells)
        extra = sorted(cells - goal)
        problems.append(f"final cells differ from the goal (missing {missing}, extra {extra})")
    elif result.status != "formed" and not cells <= goal:
        problems.append(f"cells outside the goal: {sorted(cells - goal)}")
    if cells and not connected(cells, (0, 0)):
        problems.append("the organism is not connected through the seed")
    tol = result.config.overlap_tolerance
    if result.max_overlap > tol:
        problems.append(f"bodies overlapped by {result.max_overlap:.3f} (tolerance {tol})")
    if not result.inside_arena:
        problems.append("a robot left the arena")
    failed = set((result.fault_counts or {}).get("failed_robots", ()))
    if failed & set(result.docked_robots):
        problems.append(f"failed robots docked: {sorted(failed & set(result.docked_robots))}")
    return Verdict(tuple(problems))
