"""A recorded run as plain numpy arrays, read back from its ``.rrd`` (``shapec.record.reader``).

What ``shapec render`` draws: the arena's static shapes, every robot's position (and heading,
for physics runs) and state at every sample, the trails, the scalar series, and (when the run
has them) its organisms' frames and a repair's marks. No rerun here:
the reader fills it, the drawing (``shapec.record.render``) only reads it.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

Rgb = tuple[int, int, int]


@dataclass
class Marks:
    """Shapes that change over a run (a repair's marks): row k holds from ``times[k]`` on."""

    times: np.ndarray  # (K,) seconds or steps, ascending
    rows: list[list[np.ndarray]]  # each row's strips (k, 2), or points (1, 2)
    labels: list[list[str]] = field(default_factory=list)  # each row's labels (or none)

    def at(self, t: float) -> tuple[list[np.ndarray], list[str]]:
        """The shapes (and labels) shown at time ``t``: none before the first row."""
        k = int(np.searchsorted(self.times, t + 1e-9, side="right")) - 1
        if k < 0:
            return [], []
        return self.rows[k], self.labels[k] if k < len(self.labels) else []


@dataclass(frozen=True)
class Organism:
    """One organism of a several-organism run: its name and its frame (a closed strip)."""

    name: str
    frame: np.ndarray  # (5, 2)

    def box(self) -> tuple[float, float, float, float]:
        (x0, y0), (x1, y1) = self.frame.min(axis=0), self.frame.max(axis=0)
        return float(x0), float(y0), float(x1), float(y1)


@dataclass
class Playback:
    """One recorded run, sample by sample.

    ``times`` are seconds (``sim_time``) or steps (``step``); ``xy`` is (T, N, 2) in world
    coordinates (y up), ``heading`` (T, N) radians from +x or None for grid plans, ``states``
    (T, N) class ids into ``state_names`` / ``state_colours``.
    """

    title: str
    timeline: str
    times: np.ndarray
    xy: np.ndarray
    heading: np.ndarray | None
    states: np.ndarray
    state_names: list[str]
    state_colours: list[Rgb]
    labels: list[str] = field(default_factory=list)
    walls: list[np.ndarray] = field(default_factory=list)
    obstacles: list[np.ndarray] = field(default_factory=list)
    obstacle_cells: np.ndarray | None = None  # (k, 2) blocked cells of a grid map
    goal_cells: list[np.ndarray] = field(default_factory=list)  # closed outlines
    goal_outline: list[np.ndarray] = field(default_factory=list)  # segments or strips
    series: dict[str, tuple[np.ndarray, np.ndarray]] = field(default_factory=dict)
    #: Several organisms: each one's name and frame (empty: one organism).
    organisms: list[Organism] = field(default_factory=list)
    #: Self-repair: vacant cells' marks, refilled cells' centres, dropped robots' rings.
    vacancies: Marks | None = None
    refilled: Marks | None = None
    dropped: Marks | None = None

    @property
    def seconds(self) -> bool:
        """Whether ``times`` are seconds (a physics run) rather than plan steps."""
        return self.timeline == "sim_time"

    @property
    def robots(self) -> int:
        return int(self.xy.shape[1])

    def index_at(self, t: float) -> int:
        """The last sample at or before time ``t`` (the first one for t before the start)."""
        return max(0, int(np.searchsorted(self.times, t, side="right")) - 1)

    def extent(self) -> tuple[float, float, float, float]:
        """(x0, y0, x1, y1) around the walls, or around everything drawn when there are none."""
        pts = [w.reshape(-1, 2) for w in self.walls]
        if not pts:
            pts = [self.xy.reshape(-1, 2), *(g.reshape(-1, 2) for g in self.goal_cells)]
        allp = np.concatenate(pts) if pts else np.zeros((1, 2))
        x0, y0 = allp.min(axis=0)
        x1, y1 = allp.max(axis=0)
        return float(x0), float(y0), float(x1), float(y1)

    def goal_extent(self) -> tuple[float, float, float, float] | None:
        """(x0, y0, x1, y1) of the goal cells, or None when the run has no goal drawn."""
        if not self.goal_cells:
            return None
        pts = np.concatenate([g.reshape(-1, 2) for g in self.goal_cells])
        x0, y0 = pts.min(axis=0)
        x1, y1 = pts.max(axis=0)
        return float(x0), float(y0), float(x1), float(y1)

    def organism_cells(self) -> list[list[int]]:
        """Several organisms: the goal cells (indices into ``goal_cells``) inside each frame."""
        centres = [np.asarray(c).reshape(-1, 2)[:4].mean(axis=0) for c in self.goal_cells]
        out = []
        for org in self.organisms:
            x0, y0, x1, y1 = org.box()
            out.append([k for k, (x, y) in enumerate(centres)
                        if x0 < x < x1 and y0 < y < y1])  # fmt: skip
        return out

    def module_ids(self) -> list[int] | None:
        """Each goal cell's module id within its own organism (several organisms), else None
        (its index is its id)."""
        if not self.organisms:
            return None
        ids = list(range(len(self.goal_cells)))
        for cells in self.organism_cells():
            for local, k in enumerate(cells):
                ids[k] = local
        return ids
