"""Each labelled agent's true grid distances to its own goal, in compact rows (numba BFS).

One BFS per agent from its goal (``kernels.bfs_rows``), filled in batches between two looks
at the clock. Rows are uint16 (2 bytes a cell) whenever every distance fits below 65,535,
which any map with fewer free cells does: 10,000 agents on 256 x 256 take 1.3 GB, half of
the int32 table ``problem.goal_distances`` builds for the anonymous planners. Beyond
``MAX_TABLE_BYTES`` the planners refuse, naming both ways out (a smaller map, fewer agents).
"""

from __future__ import annotations

import time
from collections.abc import Callable

import numpy as np

from shapec.formers.astar.kernels import bfs_rows
from shapec.formers.astar.problem import (
    MAX_DISTANCE_ENTRIES,
    GridProblem,
    PlanningStopped,
    Status,
    goal_distances,
    neighbour_table,
)

#: Largest per-agent table the labelled planners build (bytes).
MAX_TABLE_BYTES = 2_500_000_000
#: Agents per batch of BFS between two looks at the clock.
BATCH = 64
#: Seconds between two progress reports (10,000 agents on 256 x 256 take 5-15 s).
PROGRESS_EVERY_S = 0.25
#: The unreachable value of a uint16 row.
FAR16 = np.iinfo(np.uint16).max
#: The unreachable value of an int32 row (the one ``problem.UNREACHABLE`` uses).
FAR32 = np.iinfo(np.int32).max // 4


def far_of(dist: np.ndarray) -> int:
    """The value that marks an unreachable cell in ``dist``."""
    return int(FAR16) if dist.dtype == np.uint16 else int(FAR32)


def agent_distances(
    problem: GridProblem, deadline: float | None = None,
    progress: Callable[[dict], None] | None = None,
) -> np.ndarray:  # fmt: skip
    """Row i: the distance from agent i's goal to every cell, shape (agents, cells).

    PlanningStopped (FAILED) when the table would exceed ``MAX_TABLE_BYTES``, (TIMEOUT) when
    ``deadline`` (a ``time.perf_counter()`` value) passes between two batches. ``progress``:
    phase "distances" with the rows done, every ``PROGRESS_EVERY_S``.
    """
    n = problem.n
    cells = problem.grid.width * problem.grid.height
    free = int((~problem.grid.blocked).sum())
    dtype = np.uint16 if free < FAR16 else np.int32
    size = n * cells * np.dtype(dtype).itemsize
    if size > MAX_TABLE_BYTES:
        most = MAX_TABLE_BYTES // (cells * np.dtype(dtype).itemsize)
        raise PlanningStopped(Status.FAILED, (
            f"the distance table ({n:,} agents x {cells:,} map cells, {size / 1e9:.1f} GB) "
            f"would exceed {MAX_TABLE_BYTES / 1e9:.1f} GB: give a smaller map (--map) or "
            f"fewer agents (-k {most:,} or less on this map)"
        ))  # fmt: skip
    nbr = neighbour_table(problem).astype(np.int32)
    goals = np.array([problem.index(g) for g in problem.goals], dtype=np.int32)
    out = np.empty((n, cells), dtype=dtype)
    far = far_of(out)
    last = time.perf_counter()
    for lo in range(0, n, BATCH):
        now = time.perf_counter()
        if progress is not None and now - last > PROGRESS_EVERY_S:
            last = now
            progress({"phase": "distances", "message": f"{lo:,} of {n:,} agents' rows"})
        if deadline is not None and now > deadline:
            raise PlanningStopped(
                Status.TIMEOUT,
                f"the planning deadline passed (distances: {lo:,} of {n:,} agents done)",
            )
        bfs_rows(nbr, goals, lo, min(n, lo + BATCH), out, far)
    return out


def goal_rows(
    problem: GridProblem, deadline: float | None = None,
    progress: Callable[[dict], None] | None = None,
) -> np.ndarray:  # fmt: skip
    """Row j: the distance from goal cell j to every cell (anonymous or labelled).

    int32 (``problem.goal_distances``, what the anonymous planners were tuned on) while the
    table fits its limit, else the compact rows of ``agent_distances`` (which report
    ``progress``: the int32 table is at most a second or two).
    """
    cells = problem.grid.width * problem.grid.height
    if problem.n * cells <= MAX_DISTANCE_ENTRIES:
        return goal_distances(problem, deadline)
    return agent_distances(problem, deadline, progress)
