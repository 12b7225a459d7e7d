"""Which goal cells hold a module at each sample: per-organism counts and vacancies.

Read from the trace alone, as the recording shows it: a goal cell is held at a sample when a
robot counted as a module (a DAM robot in a module state, any robot of a grid plan) has its
centre within ``TOLERANCE`` of the cell's centre. A cell that was held and is empty again is a
*vacancy* (a module dropped out, or was taken off to be re-formed) until a module holds it
again: the cell was *refilled* then. No rerun here; ``groups`` and ``repairs`` log what this
finds, in the colours below, which ``shapec render`` uses too.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from shapec.record import style

Rgb = tuple[int, int, int]

#: One colour an organism (its frame and docked curve), none of them a state colour's twin.
ORGANISM_COLOURS: tuple[Rgb, ...] = (
    (0, 120, 180), (200, 110, 0), (120, 60, 160), (0, 140, 120), (170, 40, 90),
    (110, 110, 30), (60, 60, 60), (40, 90, 200),
)  # fmt: skip
#: A vacant cell's mark and a dropped robot's ring; a refilled cell's disc.
VACANT: Rgb = (170, 0, 60)
REFILLED: Rgb = (235, 175, 0)

#: How far from a goal cell's centre a module may sit and still hold it, in robot sides.
TOLERANCE = 0.3
#: DAM states of a robot that is part of an organism (normalised names, ``style.normalise``).
MODULE_STATES = frozenset({"recruitment", "inorganism", "disassembly", "organism", "docked",
                           "seed"})  # fmt: skip


@dataclass(frozen=True)
class Vacancy:
    """A goal cell left empty after a module had held it: from ``opened`` (the first sample
    it was empty) to ``filled`` (the first sample a module held it again; None: still open at
    the run's end)."""

    cell: int  # index into the trace's goal cells
    opened: float
    filled: float | None


def module_mask(states: np.ndarray, names: Sequence[str]) -> np.ndarray:
    """(T, N) where a robot is in one of the ``MODULE_STATES``."""
    ids = [k for k, n in enumerate(names) if style.normalise(n) in MODULE_STATES]
    return np.isin(states, ids)


#: Robot samples looked up at a time (bounds the memory of a long run of a big organism).
CHUNK = 1 << 21


def occupancy(goal_cells: Sequence[Sequence[float]], xy: np.ndarray,
              counted: np.ndarray) -> np.ndarray:  # fmt: skip
    """(T, M) whether goal cell m is held at sample t by a ``counted`` (T, N) robot at ``xy``
    (T, N, 2). Only the counted robots are looked up: a module count, not a swarm's."""
    goals = np.asarray(goal_cells, dtype=np.float64).reshape(-1, 2)
    held = np.zeros((xy.shape[0], len(goals)), dtype=bool)
    if not len(goals):
        return held
    lookup = _lattice_lookup(goals)
    per_sample = max(1, CHUNK // max(1, xy.shape[1]))
    for t0 in range(0, xy.shape[0], per_sample):
        steps, robots = np.nonzero(counted[t0 : t0 + per_sample])
        if len(steps):
            cell = lookup(xy[t0 + steps, robots])
            on = cell >= 0
            held[t0 + steps[on], cell[on]] = True
    return held


def _lattice_lookup(goals: np.ndarray) -> Callable[[np.ndarray], np.ndarray]:
    """points (P, 2) -> the goal cell within ``TOLERANCE`` of each, or -1. Goal cells on one
    unit lattice (every former's) are found by rounding into an index grid; others by a k-d
    tree."""
    origin = goals[0]
    rel = goals - origin
    cells = np.rint(rel).astype(np.int64)
    if not np.allclose(rel, cells, atol=1e-6):
        from scipy.spatial import cKDTree

        tree = cKDTree(goals)

        def nearest(points: np.ndarray) -> np.ndarray:
            dist, cell = tree.query(points, distance_upper_bound=TOLERANCE)
            return np.where(np.isfinite(dist), cell, -1)

        return nearest
    low = cells.min(axis=0)
    shape = cells.max(axis=0) - low + 1
    grid = np.full(shape, -1, dtype=np.int64)
    grid[cells[:, 0] - low[0], cells[:, 1] - low[1]] = np.arange(len(goals))

    def on_lattice(points: np.ndarray) -> np.ndarray:
        p = points - origin
        near = np.rint(p)
        close = np.hypot(*(p - near).T) < TOLERANCE
        ij = near.astype(np.int64) - low
        inside = close & np.all((ij >= 0) & (ij < shape), axis=1)
        out = np.full(len(points), -1, dtype=np.int64)
        out[inside] = grid[ij[inside, 0], ij[inside, 1]]
        return out

    return on_lattice


def vacancies(held: np.ndarray, times: np.ndarray) -> list[Vacancy]:
    """Every vacancy of ``held`` (T, M), in the order they opened."""
    out: list[Vacancy] = []
    for m in range(held.shape[1]):
        col = held[:, m]
        if not col.any():
            continue
        change = np.flatnonzero(col[1:] != col[:-1]) + 1  # samples where the cell changes
        for k in change[~col[change]]:  # emptied at sample k
            later = change[(change > k) & col[change]]
            filled = float(times[later[0]]) if len(later) else None
            out.append(Vacancy(m, float(times[k]), filled))
    return sorted(out, key=lambda v: (v.opened, v.cell))
