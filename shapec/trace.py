"""Run traces: what a former hands to the recorder and the statistics writers.

Formers never import rerun; they fill one of these plain containers (numpy arrays, lists) and
the recorder (``shapec.record``) turns it into a ``.rrd`` file. Fields may be added with
defaults; none are renamed or removed, since both formers and the recorder depend on them.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from shapec.lattice import Cell


@dataclass(frozen=True)
class Event:
    """A text event on the run's timeline (``time`` is sim seconds, or the step for grid plans)."""

    time: float
    kind: str  # e.g. recruit_started, docked, collision, restart, token, finished, timeout
    text: str
    robot: int | None = None
    level: str = "INFO"  # INFO, WARN, ERROR, DEBUG (rerun's TextLog levels)
    #: Several organisms: the index (into the trace's ``organisms``) of the one it concerns.
    organism: int | None = None


@dataclass(frozen=True)
class Part:
    """One organism of a several-organism run: its name and its goal cells' slice
    ``goal_cells[first:end]`` of the trace (the organisms' cells follow one another)."""

    name: str
    first: int
    end: int


@dataclass(frozen=True)
class RunInfo:
    """Static description of a run: enough to derive a deterministic recording id."""

    algo: str  # "dam" or "astar"
    organism: str  # organism name
    seed: int
    config: dict[str, Any]  # the full effective configuration, JSON-serialisable
    plan_text: str = ""  # the compiled plan as text (compile's text output)
    statistics: dict[str, Any] = field(default_factory=dict)  # final statistics


@dataclass
class GridTrace:
    """A grid plan (A*): every robot's cell at every step, on a map of blocked cells.

    ``paths[t, i]`` is robot i's (x, y) cell at step t; shape (steps + 1, robots, 2), int.
    """

    paths: np.ndarray
    width: int
    height: int
    obstacles: np.ndarray  # (k, 2) int blocked cells
    goal_cells: list[Cell]
    events: list[Event] = field(default_factory=list)
    #: Scalar series over the search (e.g. "search/expansions", "search/open_size"), each a
    #: pair (x values, y values) where x is the expansion count at which it was sampled.
    search_series: dict[str, tuple[np.ndarray, np.ndarray]] = field(default_factory=dict)
    #: Several organisms planned together: each one's goal cells (empty: one organism).
    organisms: list[Part] = field(default_factory=list)


@dataclass
class SimTrace:
    """A physics run (DAM): robot poses and states sampled at ``times``.

    ``poses[t, i] = (x, y, phi)`` in arena units (robot side = 1), phi in radians from +x;
    ``states[t, i]`` indexes ``state_names``. Sampling may be coarser than the physics step.
    """

    times: np.ndarray  # (T,) float seconds of simulated time
    poses: np.ndarray  # (T, N, 3) float
    states: np.ndarray  # (T, N) int
    state_names: list[str]
    arena: tuple[float, float]  # width, height; the arena spans [0, w] x [0, h]
    obstacles: list[np.ndarray] = field(default_factory=list)  # polygons, each (k, 2)
    goal_cells: list[tuple[float, float]] = field(default_factory=list)  # world centres
    goal_headings: list[float] = field(default_factory=list)  # world angles, radians
    #: Planned approach paths: (time planned, robot id, (k, 2) waypoints).
    approach_paths: list[tuple[float, int, np.ndarray]] = field(default_factory=list)
    #: The recruit target of the moment: (T, 2) world point, NaN where nobody is recruited.
    recruit_target: np.ndarray | None = None
    events: list[Event] = field(default_factory=list)
    #: Scalar series sampled at ``times`` (e.g. "modules_docked", "recruit_attempts").
    series: dict[str, np.ndarray] = field(default_factory=dict)
    #: Several organisms from one swarm: each one's goal cells (empty: one organism).
    organisms: list[Part] = field(default_factory=list)
