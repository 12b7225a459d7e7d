"""A recorded run as plain numpy arrays, read back from its ``.rrd`` (``shapec.record.reader``).

What ``shapec render`` draws: the arena's static shapes, every robot's position (and heading,
for physics runs) and state at every sample, the trails, and the scalar series. No rerun here:
the reader fills it, the drawing (``shapec.record.render``) only reads it.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

Rgb = tuple[int, int, int]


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
