"""Independent plan validator for grid plans: trusts nothing the planners computed.

A plan ``paths`` (steps + 1, robots, 2) is valid when it starts on the start cells (as a
multiset), every step each robot waits or moves one cell up/down/left/right, no robot is ever
off the map or on an obstacle, no two robots share a cell at any step (vertex conflict), no
two robots swap cells in one step (swap conflict), and the final cells are exactly the goal
cells as a set. ``labelled=True``: robot i starts on ``starts[i]`` and ends on ``goals[i]``.
``sequential=True`` also demands at most one moving robot per step (the thesis' joint model).
It uses only numpy and the map, so the CLI and the tests can run it on any planner's output,
or on paths read back from ``--json --paths``.
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Sequence

import numpy as np

from shapec.formers.base import Verdict
from shapec.lattice import Cell
from shapec.maps import GridMap

#: At most this many problems are listed (the first ones found).
MAX_ERRORS = 10


def _cells(a: np.ndarray) -> Counter[Cell]:
    return Counter((int(x), int(y)) for x, y in a)


def validate_plan(
    grid: GridMap,
    starts: Sequence[Cell],
    goals: Sequence[Cell],
    paths: np.ndarray,
    *,
    sequential: bool = False,
    labelled: bool = False,
) -> Verdict:
    """Check a plan against every rule above; returns the verdict and the first problems."""
    errors: list[str] = []
    p = np.asarray(paths)
    n = len(starts)
    if p.ndim != 3 or p.shape[2] != 2 or p.shape[0] < 1 or p.shape[1] != n:
        return Verdict((f"paths must have shape (steps+1, {n}, 2), got {p.shape}",))
    p = p.astype(np.int64)
    if labelled and not all(tuple(int(v) for v in p[0, i]) == tuple(starts[i]) for i in range(n)):
        errors.append("step 0: the robots are not on their own start cells")
    elif _cells(p[0]) != Counter(tuple(s) for s in starts):
        errors.append("step 0: the robots are not on the start cells")
    xs, ys = p[..., 0], p[..., 1]
    inside = (xs >= 0) & (xs < grid.width) & (ys >= 0) & (ys < grid.height)
    if not inside.all():
        t, i = map(int, np.argwhere(~inside)[0])
        errors.append(f"step {t}: robot {i} at {tuple(p[t, i])} is off the map")
    else:
        on_obstacle = grid.blocked[ys, xs]
        for t, i in np.argwhere(on_obstacle)[:MAX_ERRORS]:
            errors.append(f"step {t}: robot {i} at {tuple(p[t, i])} is on an obstacle")
    if p.shape[0] > 1:
        step = np.abs(np.diff(p, axis=0)).sum(axis=2)
        for t, i in np.argwhere(step > 1)[:MAX_ERRORS]:
            errors.append(
                f"step {t}->{t + 1}: robot {i} jumps {tuple(p[t, i])} -> {tuple(p[t + 1, i])}"
            )
        if sequential:
            movers = (step > 0).sum(axis=1)
            for t in np.nonzero(movers > 1)[0][:MAX_ERRORS]:
                errors.append(f"step {t}->{t + 1}: {movers[t]} robots move at once")
    errors.extend(_conflicts(grid, p))
    if labelled:
        if len(goals) != n:
            errors.append(f"{len(goals)} goals for {n} robots")
        else:
            wrong = [i for i in range(n) if tuple(int(v) for v in p[-1, i]) != tuple(goals[i])]
            for i in wrong[:MAX_ERRORS]:
                errors.append(f"step {p.shape[0] - 1}: robot {i} ends on {tuple(p[-1, i])}, "
                              f"not its goal {tuple(goals[i])}")  # fmt: skip
    elif set(_cells(p[-1])) != {tuple(g) for g in goals} or len(goals) != n:
        missing = {tuple(g) for g in goals} - set(_cells(p[-1]))
        errors.append(f"final cells differ from the goal cluster (goal cells left empty: "
                      f"{sorted(missing)[:5]})")  # fmt: skip
    return Verdict(tuple(errors[:MAX_ERRORS]))


def _conflicts(grid: GridMap, p: np.ndarray) -> list[str]:
    """Vertex conflicts (two robots in one cell) and swaps (two robots trading cells)."""
    errors: list[str] = []
    w = grid.width
    flat = p[..., 1] * w + p[..., 0]  # (T+1, N)
    for t in range(flat.shape[0]):
        row = flat[t]
        uniq, counts = np.unique(row, return_counts=True)
        if (counts > 1).any():
            c = int(uniq[counts > 1][0])
            who = np.nonzero(row == c)[0].tolist()
            errors.append(f"step {t}: robots {who} share cell {(c % w, c // w)}")
            if len(errors) >= MAX_ERRORS:
                return errors
    for t in range(flat.shape[0] - 1):
        a, b = flat[t], flat[t + 1]
        moving = np.nonzero(a != b)[0]
        if moving.size < 2:
            continue
        # A swap: some robot moves a -> b while another moves b -> a.
        edges = {(int(a[i]), int(b[i])): int(i) for i in moving}
        for (u, v), i in edges.items():
            j = edges.get((v, u))
            if j is not None and i < j:
                errors.append(
                    f"step {t}->{t + 1}: robots {i} and {j} swap cells "
                    f"{(u % w, u // w)} and {(v % w, v // w)}"
                )
                if len(errors) >= MAX_ERRORS:
                    return errors
    return errors
