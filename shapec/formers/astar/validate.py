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
    """Vertex conflicts (two robots in one cell) and swaps (two robots trading cells).

    Vectorised over all steps at once (10,000 robots x 500 steps check in about a second):
    a vertex conflict is a repeated (step, cell) key, a swap a move a -> b at step t whose
    reverse b -> a is among the moves of the same step.
    """
    errors: list[str] = []
    w = grid.width
    v = grid.width * grid.height
    flat = (p[..., 1] * w + p[..., 0]).astype(np.int64)  # (T+1, N)
    steps = np.arange(flat.shape[0], dtype=np.int64)[:, None]
    keys = np.sort((steps * v + flat).ravel())
    dup = np.unique(keys[1:][keys[1:] == keys[:-1]])
    for key in dup.tolist():
        t, c = divmod(key, v)
        who = np.nonzero(flat[t] == c)[0].tolist()
        errors.append(f"step {t}: robots {who} share cell {(c % w, c // w)}")
        if len(errors) >= MAX_ERRORS:
            return errors
    a, b = flat[:-1], flat[1:]
    t_idx, i_idx = np.nonzero(a != b)
    if t_idx.size < 2:
        return errors
    u, x = a[t_idx, i_idx], b[t_idx, i_idx]
    fwd = (t_idx * v + u) * v + x
    rev = (t_idx * v + x) * v + u
    hit = np.nonzero(np.isin(rev, fwd))[0]
    pos = {int(k): int(i) for k, i in zip(fwd[hit], i_idx[hit], strict=True)}
    for k in hit:
        i, j = int(i_idx[k]), pos[int(rev[k])]
        if i < j:
            t, cu, cx = int(t_idx[k]), int(u[k]), int(x[k])
            errors.append(
                f"step {t}->{t + 1}: robots {i} and {j} swap cells "
                f"{(cu % w, cu // w)} and {(cx % w, cx // w)}"
            )
            if len(errors) >= MAX_ERRORS:
                return errors
    return errors
