"""Pictures and short animations of a recorded run (``shapec render``), drawn with matplotlib.

A frame shows the arena (walls, obstacles, goal, trails: a big swarm's of the last 10 s only,
every robot coloured by its state, its front marked), a close-up of the goal cluster when the
arena is much larger than it (robot ids on the robots; module ids, as ``shapec show`` numbers
them, on the robots in place and in the empty goal cells), and the robots per state and
modules in place up to the frame's time, with its legend beside the
plot, not over it. Grid plans (A*) label their axes in map cells, y = row from the top, as the
text report counts them.

Speed: everything that does not move is drawn once and kept as a background image; each frame
restores it and draws only the robots, trails, labels, curves and the title (matplotlib
blitting), so an animation of a hundred frames takes seconds. An animation lasts ``length``
seconds whatever the run's length: frames between two samples move the robots along the line
between them. GIFs use one fixed palette built from the state colours (``fixed_palette``), so a
colour never changes from frame to frame. Works on a ``Playback``; no rerun here.
"""

from __future__ import annotations

import io
from collections.abc import Iterator
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from shapec.lattice import wrap
from shapec.record.occupancy import ORGANISM_COLOURS, REFILLED, VACANT
from shapec.record.playback import Playback

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure
    from PIL import Image as PILImage

#: Ids are written on every robot in the arena up to this many robots (if big enough to read),
#: and in the close-up on every robot in view, up to LABEL_DOCKED of them.
LABEL_ALL = 40
LABEL_DOCKED = 400
#: A label needs a robot at least this many pixels wide (below it text is only ink).
LABEL_MIN_PX = 18.0
#: Robot id over module id needs this many pixels a cell; below it the robot id alone.
TWO_LINES_PX = 28.0
#: A close-up of the goal is drawn when the arena is this many times wider than the goal.
ZOOM_RATIO = 2.5
#: Trail samples per robot drawn in one frame (older samples are thinned out).
TRAIL_POINTS = 150
#: States that count as "in place" for the docked curve of grid plans and the labels.
IN_PLACE = ("inorganism", "ongoal", "docked", "organism", "seed")
#: Above LABEL_ALL robots, trails cover only the last seconds (steps): hundreds of full trails
#: are a fog (the viewer's layout does the same, ``record.blueprint.SHORT_TRAIL_S``).
SHORT_TRAIL_S = 10.0
SHORT_TRAIL_STEPS = 5
#: Trails are the state colour at this opacity over the white arena.
TRAIL_ALPHA = 0.25
#: A dropped robot's label size (points) in a panel that labels no robots.
MARK_FONT = 7.0
#: A refilled cell's mark: a thick gold square along the new module's edges.
REFILL_SQUARE = 0.46 * np.array([[-1, -1], [1, -1], [1, 1], [-1, 1], [-1, -1]], dtype=float)
#: Several organisms: close-ups side by side, in rows of at most this many.
CLOSE_UPS_A_ROW = 3

ANIMATION_SUFFIXES = (".gif", ".mp4")
#: Frame sizes in pixels: GIF frames are held in memory until the file is written.
GIF_SIZE = (960, 540)
VIDEO_SIZE = (1280, 720)
PICTURE_SUFFIXES = (".png",)
#: The default animation length, seconds (``shapec render --length``).
DEFAULT_LENGTH_S = 10.0


def _colour(rgb: tuple[int, int, int]) -> tuple[float, float, float]:
    return rgb[0] / 255, rgb[1] / 255, rgb[2] / 255


def _norm(name: str) -> str:
    return "".join(ch for ch in name.lower() if ch.isalpha())


def in_place(run: Playback) -> np.ndarray:
    """(T, N) True where a robot is part of the organism (docked, or on a goal cell)."""
    ids = [k for k, n in enumerate(run.state_names) if _norm(n) in IN_PLACE]
    return np.isin(run.states, ids)


def docked_counts(run: Playback) -> np.ndarray:
    """(T,) modules in place per sample: the run's own ``modules_docked`` series where it was
    recorded (it counts the seed), else the robots in an in-place state."""
    series = run.series.get("modules_docked")
    if series is not None and len(series[0]):
        t, y = series
        k = np.clip(np.searchsorted(t, run.times, side="right") - 1, 0, len(y) - 1)
        return y[k].astype(np.int64)
    return in_place(run).sum(axis=1)


def pose_at(run: Playback, t: float) -> tuple[int, np.ndarray, np.ndarray | None]:
    """(sample k at or before t, (N, 2) positions, (N,) headings or None) at time ``t``:
    between two samples the robots are on the straight line between them (headings turn the
    short way), so an animation longer than the run still moves smoothly."""
    k = run.index_at(t)
    xy, heading = run.xy[k], None if run.heading is None else run.heading[k]
    if k + 1 < len(run.times) and run.times[k + 1] > run.times[k] and t > run.times[k]:
        f = min(1.0, (t - float(run.times[k])) / float(run.times[k + 1] - run.times[k]))
        xy = xy + f * (run.xy[k + 1] - xy)
        if run.heading is not None and heading is not None:
            turn = wrap(run.heading[k + 1] - heading)
            heading = heading + f * turn
    return k, xy, heading


def outlines(xy: np.ndarray, heading: np.ndarray | None) -> np.ndarray:
    """(N, 5, 2) the robots' squares (turned by their heading, if any)."""
    corners = np.array([[0.5, 0.5], [-0.5, 0.5], [-0.5, -0.5], [0.5, -0.5], [0.5, 0.5]]) * (
        0.96 if heading is not None else 0.84
    )
    if heading is None:
        return xy[:, None, :] + corners[None]
    c, s = np.cos(heading)[:, None], np.sin(heading)[:, None]
    x, y = corners[:, 0][None], corners[:, 1][None]
    return np.stack([c * x - s * y, s * x + c * y], axis=-1) + xy[:, None, :]


def robot_outlines(run: Playback, k: int) -> np.ndarray:
    """(N, 5, 2) the robots' squares at sample ``k``."""
    return outlines(run.xy[k], None if run.heading is None else run.heading[k])


def _noses(xy: np.ndarray, h: np.ndarray) -> np.ndarray:
    """(N, 2, 2) a short bar on each robot's front edge (physics runs)."""
    front = np.stack([np.cos(h), np.sin(h)], axis=1)
    side = np.stack([-np.sin(h), np.cos(h)], axis=1)
    mid = xy + 0.4 * front
    return np.stack([mid - 0.3 * side, mid + 0.3 * side], axis=1)


def _time_text(run: Playback, t: float) -> str:
    return f"t = {t:.1f} s" if run.seconds else f"step {t:.0f}"


def map_top(run: Playback) -> float | None:
    """Grid plans: the y of the map's top row (rows count down from it), else None."""
    if run.seconds:
        return None
    return run.extent()[3] - 0.5 if run.walls else float(run.xy[..., 1].max())


def _hex(rgb: tuple[int, int, int]) -> str:
    return "#{:02x}{:02x}{:02x}".format(*rgb)


class _RepairMarks:
    """A repair's marks in one panel (``Playback.vacancies`` / ``refilled`` / ``dropped``):
    gold edges on refilled modules, crimson X-in-squares on vacant cells and rings with a
    label around dropped robots, as the recording marks them (``shapec.record.repairs``)."""

    def __init__(self, ax: Axes, run: Playback) -> None:
        from matplotlib.collections import LineCollection

        self.ax, self.run = ax, run
        self.refill = LineCollection([], colors=_hex(REFILLED), lw=2.2, animated=True)
        self.vacant = LineCollection([], colors=_hex(VACANT), lw=1.6, animated=True)
        self.rings = LineCollection([], colors=_hex(VACANT), lw=1.2, animated=True)
        for artist in (self.refill, self.vacant, self.rings):
            ax.add_collection(artist)
        self.texts: list[Any] = []

    def over(self, t: float, font: float) -> list[Any]:
        """The artists drawn after the robots: a gold square along a refilled module's edges
        (robots are filled squares here, so a mark under them would be hidden; the edges
        keep the id label free), vacancies, dropped robots' rings and labels."""
        drawn: list[Any] = []
        if self.run.refilled is not None:
            points, _ = self.run.refilled.at(t)
            self.refill.set_segments([p.reshape(2) + REFILL_SQUARE for p in points])
            drawn.append(self.refill)
        if self.run.vacancies is not None:
            self.vacant.set_segments(self.run.vacancies.at(t)[0])
            drawn.append(self.vacant)
        if self.run.dropped is not None:
            rings, names = self.run.dropped.at(t)
            self.rings.set_segments(rings)
            drawn.append(self.rings)
            while len(self.texts) < len(rings):
                self.texts.append(self.ax.text(0, 0, "", ha="center", va="bottom",
                                               fontsize=font, color=_hex(VACANT), clip_on=True,
                                               weight="bold", animated=True))  # fmt: skip
            for text, ring, name in zip(self.texts, rings, names, strict=False):
                top = ring[:, 1].max()
                text.set_position((float(ring[:, 0].mean()), float(top) + 0.1))
                text.set_text(name)
                drawn.append(text)
        return drawn


class _ArenaPanel:
    """One map axes: static shapes drawn once, robots, trails and labels updated per frame."""

    def __init__(self, ax: Axes, run: Playback, box: tuple[float, float, float, float],
                 margin: float, *, trails: bool, labels: str, modules: bool) -> None:  # fmt: skip
        from matplotlib.collections import LineCollection, PolyCollection

        self.ax, self.run, self.labels = ax, run, labels
        ax.set_facecolor("white")
        ax.tick_params(labelsize=8)
        if run.obstacle_cells is not None and len(run.obstacle_cells):
            squares = run.obstacle_cells[:, None, :] + np.array(
                [[-0.5, -0.5], [0.5, -0.5], [0.5, 0.5], [-0.5, 0.5]]
            )
            ax.add_collection(PolyCollection(squares, facecolors="0.45", edgecolors="none"))
        for strip in run.obstacles:
            ax.fill(strip[:, 0], strip[:, 1], color="0.45", lw=0)
        if run.walls:
            ax.add_collection(LineCollection(run.walls, colors="0.2", lw=1.5))
        if run.goal_cells:
            ax.add_collection(
                PolyCollection(run.goal_cells, facecolors="#cfe8cf", edgecolors="#8fbf8f", lw=0.5)
            )
        if run.goal_outline:
            ax.add_collection(LineCollection(run.goal_outline, colors="0.35", lw=1.2))
        self.modules = modules and bool(run.goal_cells)
        self.centres = np.asarray([np.asarray(c).reshape(-1, 2)[:4].mean(axis=0)
                                   for c in run.goal_cells]).reshape(-1, 2)  # fmt: skip
        # Several organisms: a module's id within its own organism, as ``shapec show`` has it.
        self.ids = run.module_ids() or list(range(len(self.centres)))
        for org, rgb in zip(run.organisms, ORGANISM_COLOURS * len(run.organisms), strict=False):
            ax.add_collection(LineCollection([org.frame], colors=[_hex(rgb)], lw=1.0))
        self.marks = _RepairMarks(ax, run)
        self.trails = LineCollection([], lw=0.8, animated=True) if trails else None
        if self.trails is not None:
            ax.add_collection(self.trails)
        self.robots = PolyCollection([], edgecolors="black", lw=0.5, animated=True)
        ax.add_collection(self.robots)
        self.noses = LineCollection([], colors="white", lw=1.2, animated=True)
        ax.add_collection(self.noses)
        self.texts: list[Any] = []
        self.font = 0.0  # label size in points, set by ``fit_labels`` once the layout is known
        self.two_lines = False
        x0, y0, x1, y1 = box
        ax.set_xlim(x0 - margin, x1 + margin)
        ax.set_ylim(y0 - margin, y1 + margin)
        ax.set_aspect("equal", adjustable="box")
        top = map_top(run)
        if top is not None:  # A*: the text report's cells, y = map row from the top
            from matplotlib.ticker import FixedLocator, FuncFormatter, MaxNLocator

            lo, hi = ax.get_ylim()
            rows = MaxNLocator(nbins=8, integer=True).tick_values(top - hi, top - lo)
            rows = rows[(rows >= max(0.0, top - hi)) & (rows <= top - lo)]
            ax.yaxis.set_major_locator(FixedLocator(top - rows))  # round rows, not round y
            ax.xaxis.set_major_locator(MaxNLocator(integer=True))
            ax.yaxis.set_major_formatter(FuncFormatter(lambda y, _: f"{top - y:g}"))
            ax.set_xlabel("x: map column", fontsize=8)
            ax.set_ylabel("y: map row from the top", fontsize=8)

    def cell_px(self) -> float:
        """How many pixels one robot side spans in this panel (after the layout)."""
        a, b = self.ax.transData.transform([[0.0, 0.0], [1.0, 0.0]])
        return float(abs(b[0] - a[0]))

    def fit_labels(self, dpi: float) -> None:
        """Size the id labels to the robots' size in pixels; none when robots are too small."""
        px = self.cell_px()
        longest = max((len(s) for s in self.run.labels), default=2)
        if self.labels == "none" or px < LABEL_MIN_PX:
            self.labels = "none"
            return
        lines = 2 if self.modules and px >= TWO_LINES_PX else 1  # robot id over module id
        self.two_lines = lines == 2
        size_px = min(0.75 * px / (lines + 0.6), 0.85 * px / (0.6 * max(2, longest + 1)), 16.0)
        self.font = size_px * 72.0 / dpi
        for i in range(self.run.robots):
            label = self.run.labels[i] if i < len(self.run.labels) else str(i)
            self.texts.append(self.ax.text(
                0, 0, label, ha="center", va="center", fontsize=self.font, color="white",
                weight="bold", clip_on=True, animated=True, linespacing=1.0,
            ))  # fmt: skip
        if self.modules:  # an empty goal cell shows its module id (static: the background)
            for m, (x, y) in enumerate(self.centres):
                self.ax.text(x, y, f"m{self.ids[m]}", ha="center", va="center",
                             fontsize=self.font, color="0.35", clip_on=True)  # fmt: skip

    def update(self, k: int, xy: np.ndarray, heading: np.ndarray | None,
               state_rgb: np.ndarray, placed: np.ndarray,
               t: float | None = None) -> list[Any]:  # fmt: skip
        """Move the robots to ``xy`` (at time ``t``, default sample ``k``'s); the artists to
        draw for this frame."""
        run = self.run
        drawn: list[Any] = []
        if self.trails is not None:
            first = self._trail_start(k)
            stride = max(1, (k - first) // TRAIL_POINTS)
            pts = np.concatenate([run.xy[first : k + 1 : stride], xy[None]]).transpose(1, 0, 2)
            self.trails.set_segments(list(pts) if k > 0 else [])
            self.trails.set_color([(*c, TRAIL_ALPHA) for c in state_rgb])
            drawn.append(self.trails)
        t = float(run.times[k]) if t is None else t
        self.robots.set_verts(outlines(xy, heading))
        self.robots.set_facecolor(state_rgb)
        drawn.append(self.robots)
        if heading is not None:
            self.noses.set_segments(_noses(xy, heading))
            drawn.append(self.noses)
        shown = {"all": np.ones(run.robots, bool), "near": self._inside(xy)}.get(self.labels)
        if shown is not None:
            module = self._modules_under(xy) if self.modules and self.two_lines else None
            for i, text in enumerate(self.texts):
                if shown[i]:
                    text.set_position((float(xy[i, 0]), float(xy[i, 1])))
                    robot = run.labels[i] if i < len(run.labels) else str(i)
                    m = -1 if module is None else int(module[i])
                    text.set_text(robot if m < 0 or not placed[i] else f"{robot}\nm{self.ids[m]}")
                    drawn.append(text)
        drawn += self.marks.over(t, self.font or MARK_FONT)
        return drawn

    def _trail_start(self, k: int) -> int:
        """The first sample of the trails drawn at sample ``k``: all of them in small swarms."""
        run = self.run
        if run.robots <= LABEL_ALL:
            return 0
        if not run.seconds:
            return max(0, k - SHORT_TRAIL_STEPS)
        return int(np.searchsorted(run.times, run.times[k] - SHORT_TRAIL_S, side="left"))

    def _inside(self, xy: np.ndarray) -> np.ndarray:
        """(N,) robots whose centre lies in this panel's view (the close-up labels them)."""
        (x0, x1), (y0, y1) = self.ax.get_xlim(), self.ax.get_ylim()
        inside = (xy[:, 0] > x0) & (xy[:, 0] < x1) & (xy[:, 1] > y0) & (xy[:, 1] < y1)
        if inside.sum() > LABEL_DOCKED:  # a crowd at the goal: the organism's robots only
            inside &= self._modules_under(xy) >= 0
        return inside

    def _modules_under(self, xy: np.ndarray) -> np.ndarray:
        """(N,) the module whose goal cell holds each robot's centre, or -1."""
        if not len(self.centres):
            return np.full(len(xy), -1)
        d = np.linalg.norm(xy[:, None, :] - self.centres[None], axis=2)
        near = d.argmin(axis=1)
        return np.where(d[np.arange(len(xy)), near] < 0.5, near, -1)


class FrameDrawer:
    """Draws frames of one run on one reused figure (``frame(t)`` -> RGB array)."""

    def __init__(self, run: Playback, *, width: int = 1280, height: int = 720) -> None:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        self.run = run
        self.dpi = 100.0  # the same text size in pixels at 960 and at 1280 wide: legible
        self.fig: Figure = plt.figure(figsize=(width / self.dpi, height / self.dpi), dpi=self.dpi)
        self.placed = in_place(run)
        self.docked = docked_counts(run)
        colours = [_colour(c) for c in run.state_colours] or [(0.3, 0.3, 0.8)]
        self.rgb = np.asarray(colours)[np.clip(run.states, 0, len(colours) - 1)]  # (T, N, 3)
        self.goal = run.goal_extent()
        self.close: _ArenaPanel | None = None
        self.close_ups: list[tuple[_ArenaPanel, Any, np.ndarray, int, str]] = []
        if run.organisms:
            self._group_layout()
        else:
            self._layout()
        self.fig.subplots_adjust(left=0.05, right=0.84, top=0.88, bottom=0.09, wspace=0.18)
        self.title = self.fig.text(0.5, 0.975, "", ha="center", va="top", fontsize=12,
                                   animated=True)  # fmt: skip
        self.background: Any = None

    def _layout(self) -> None:
        """One organism: the arena, a close-up of the goal (if the arena is much larger than
        it) above the series."""
        run = self.run
        x0, _, x1, _ = run.extent()
        zoom = self.goal is not None and (x1 - x0) > ZOOM_RATIO * (self.goal[2] - self.goal[0] + 2)
        grid = self.fig.add_gridspec(2, 2, width_ratios=[3, 2], height_ratios=[3, 2],
                                     hspace=0.35)  # fmt: skip
        few = run.robots <= LABEL_ALL
        self.arena = _ArenaPanel(self.fig.add_subplot(grid[:, 0]), run, run.extent(), 0.6,
                                 trails=True, labels="all" if few else "none",
                                 modules=not zoom)  # fmt: skip
        self.arena.ax.set_title("arena", fontsize=10, loc="left")
        if zoom and self.goal is not None:
            labels = "near"
            self.close = _ArenaPanel(self.fig.add_subplot(grid[0, 1]), run, self.goal, 1.2,
                                     trails=False, labels=labels, modules=True)  # fmt: skip
            self.close.ax.set_title("organism: robot ids, m = module ids (shapec show)",
                                    fontsize=9, loc="left")  # fmt: skip
        self._series_setup(self.fig.add_subplot(grid[1, 1] if zoom else grid[:, 1]))

    def _group_layout(self) -> None:
        """Several organisms: a smaller arena, and beside it one close-up an organism (rows of
        ``CLOSE_UPS_A_ROW``, each titled with its modules docked) above the series."""
        import math

        run = self.run
        n = len(run.organisms)
        cols = min(n, CLOSE_UPS_A_ROW)
        rows = math.ceil(n / cols)
        outer = self.fig.add_gridspec(1, 2, width_ratios=[2, 3], wspace=0.12)
        right = outer[0, 1].subgridspec(rows + 1, cols, height_ratios=[2.4 / rows] * rows + [2.0],
                                        hspace=0.4, wspace=0.15)  # fmt: skip
        few = run.robots <= LABEL_ALL
        self.arena = _ArenaPanel(self.fig.add_subplot(outer[0, 0]), run, run.extent(), 0.6,
                                 trails=True, labels="all" if few else "none",
                                 modules=False)  # fmt: skip
        self.arena.ax.set_title("arena; close-ups: robot ids, m = module ids (shapec show)",
                                fontsize=9, loc="left")  # fmt: skip
        cells = run.organism_cells()
        self.placed_word = "docked" if run.seconds else "in place"  # A*: robots on goal cells
        for k, org in enumerate(run.organisms):
            ax = self.fig.add_subplot(right[k // cols, k % cols])
            x0, y0, x1, y1 = org.box()
            panel = _ArenaPanel(ax, run, (x0, y0, x1, y1), 0.3, trails=False, labels="near",
                                modules=True)  # fmt: skip
            ax.tick_params(labelsize=7)
            rgb = ORGANISM_COLOURS[k % len(ORGANISM_COLOURS)]
            title = ax.set_title("", fontsize=9, loc="left", color=_hex(rgb))
            title.set_animated(True)
            self.close_ups.append((panel, title, self._organism_docked(k), len(cells[k]),
                                   org.name))  # fmt: skip
        self._series_setup(self.fig.add_subplot(right[rows, :]))

    def _organism_docked(self, k: int) -> np.ndarray:
        """(T,) modules docked in organism ``k`` per sample (its recorded series)."""
        series = self.run.series.get(f"modules_docked/organism_{k}")
        if series is None or not len(series[0]):
            return np.zeros(len(self.run.times), dtype=np.int64)
        t, y = series
        at = np.clip(np.searchsorted(t, self.run.times, side="right") - 1, 0, len(y) - 1)
        return y[at].astype(np.int64)

    def close_figure(self) -> None:
        import matplotlib.pyplot as plt

        plt.close(self.fig)

    def _panels(self) -> list[_ArenaPanel]:
        close = [self.close] if self.close is not None else []
        return [self.arena, *close, *(c[0] for c in self.close_ups)]

    def _prepare(self) -> None:
        """Draw the still parts once and keep them (the labels need the final layout)."""
        canvas = self.fig.canvas
        canvas.draw()
        for panel in self._panels():
            panel.fit_labels(self.dpi)
        canvas.draw()
        self.background = canvas.copy_from_bbox(self.fig.bbox)  # type: ignore[attr-defined]

    def frame(self, t: float) -> np.ndarray:
        """The frame at time ``t`` as an (H, W, 3) uint8 array."""
        if self.background is None:
            self._prepare()
        run = self.run
        k, xy, heading = pose_at(run, t)
        drawn: list[Any] = []
        for panel in self._panels():
            drawn += panel.update(k, xy, heading, self.rgb[k], self.placed[k], t)
        for _panel, title, docked_k, modules, name in self.close_ups:
            title.set_text(f"{name}: {int(docked_k[k])} of {modules} {self.placed_word}")
            drawn.append(title)
        for line, y in self.lines:
            line.set_data(run.times[: k + 1], y[: k + 1])
            drawn.append(line)
        docked = int(self.docked[k])
        goal_n = len(run.goal_cells)
        of = f"{docked} of {goal_n} in place" if goal_n else f"{docked} in place"
        self.title.set_text(f"{run.title}   {_time_text(run, t)}   {of}")
        drawn.append(self.title)
        canvas = self.fig.canvas
        canvas.restore_region(self.background)  # type: ignore[attr-defined]
        for artist in drawn:
            self.fig.draw_artist(artist)
        buf = np.asarray(canvas.buffer_rgba())  # type: ignore[attr-defined]
        return np.ascontiguousarray(buf[:, :, :3])

    def _series_setup(self, ax: Axes) -> None:
        run = self.run
        ax.tick_params(labelsize=8)
        self.lines: list[tuple[Any, np.ndarray]] = []
        for s, name in enumerate(run.state_names):
            counts = (run.states == s).sum(axis=1)
            if counts.any():
                (line,) = ax.plot([], [], color=_colour(run.state_colours[s]), lw=1.4,
                                  label=name, animated=True)  # fmt: skip
                self.lines.append((line, counts))
        (line,) = ax.plot([], [], color="black", lw=2.0, ls="--", label="in place",
                          animated=True)  # fmt: skip
        self.lines.append((line, self.docked))
        for k, org in enumerate(run.organisms):  # several: each one's modules in place
            rgb = _hex(ORGANISM_COLOURS[k % len(ORGANISM_COLOURS)])
            (line,) = ax.plot([], [], color=rgb, lw=1.4, ls=":", label=f"{org.name} in place",
                              animated=True)  # fmt: skip
            self.lines.append((line, self._organism_docked(k)))
        ax.set_xlim(float(run.times[0]), max(float(run.times[-1]), float(run.times[0]) + 1e-9))
        ax.set_ylim(0, run.robots * 1.05 + 0.5)
        ax.set_xlabel("simulated time (s)" if run.seconds else "plan step", fontsize=9)
        ax.set_ylabel("robots", fontsize=9)
        # Beside the plot, never over a curve (Flocking runs along the top).
        ax.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.02, 1.0), borderaxespad=0,
                  framealpha=0.9)  # fmt: skip
        ax.grid(alpha=0.3)


def frame_times(run: Playback, fps: int, length: float) -> np.ndarray:
    """The times of an animation's frames: the whole run spread over ``length`` seconds at
    ``fps`` frames a second, whatever the run's own length (a 14-step plan lasts as long as a
    400 s simulation)."""
    start, end = float(run.times[0]), float(run.times[-1])
    frames = max(2, round(fps * length))
    return np.linspace(start, end, frames)


def _png(image: np.ndarray) -> bytes:
    from PIL import Image

    buf = io.BytesIO()
    Image.fromarray(image).save(buf, format="PNG")
    return buf.getvalue()


def render_png(run: Playback, t: float) -> bytes:
    """The frame at time ``t`` as PNG bytes."""
    drawer = FrameDrawer(run)
    try:
        return _png(drawer.frame(t))
    finally:
        drawer.close_figure()


def iter_frames(
    run: Playback, times: np.ndarray, size: tuple[int, int] = (1280, 720)
) -> Iterator[np.ndarray]:
    """The frames at ``times``, drawn one after the other on one figure of ``size`` pixels."""
    drawer = FrameDrawer(run, width=size[0], height=size[1])
    try:
        for t in times:
            yield drawer.frame(float(t))
    finally:
        drawer.close_figure()


def fixed_palette(run: Playback) -> PILImage.Image:
    """One 256-colour GIF palette for every frame: each state colour, its trail tint and its
    blends towards white and black (anti-aliased edges), the map's colours and a grey ramp.
    Nearest-colour mapping onto it keeps every state its own colour in every frame."""
    from PIL import Image

    base = [tuple(int(v) for v in c) for c in run.state_colours]
    fixed = [(207, 232, 207), (143, 191, 143), (115, 115, 115), (51, 51, 51), (89, 89, 89)]
    colours: list[tuple[int, int, int]] = []
    for c in [*base, *fixed]:
        arr = np.asarray(c, dtype=np.float64)
        for w in (0.0, 0.12, 0.25, 0.45, 0.7):  # towards white (trails, edges)
            colours.append(tuple(np.round(arr + w * (255 - arr)).astype(int)))
        for b in (0.3, 0.6):  # towards black (outlines)
            colours.append(tuple(np.round(arr * (1 - b)).astype(int)))
    greys = 256 - min(len(colours), 200)
    colours = list(dict.fromkeys(colours))[:200]
    colours += [(g, g, g) for g in np.linspace(0, 255, greys).round().astype(int).tolist()]
    colours = (colours + [(255, 255, 255)] * 256)[:256]
    pal = Image.new("P", (1, 1))
    pal.putpalette([v for c in colours for v in c])
    return pal


def write_animation(
    run: Playback, out: Path, *, fps: int, length: float, progress: Any = None
) -> int:
    """Write a GIF or MP4 of the run to ``out`` (a path the caller then renames into place);
    returns the number of frames. ``progress(done, total)`` is called after each frame."""
    times = frame_times(run, fps, length)
    gif = out.suffix.lower() == ".gif"
    frames = iter_frames(run, times, GIF_SIZE if gif else VIDEO_SIZE)
    if gif:
        from PIL import Image

        palette = fixed_palette(run)
        images = []
        for n, image in enumerate(frames, start=1):
            images.append(Image.fromarray(image).quantize(palette=palette,
                                                          dither=Image.Dither.NONE))  # fmt: skip
            if progress is not None:
                progress(n, len(times))
        images[0].save(out, format="GIF", save_all=True, append_images=images[1:],
                       duration=round(1000.0 / fps), loop=0, optimize=False)  # fmt: skip
        return len(times)
    import imageio.v2 as imageio

    kwargs = {"format": "FFMPEG", "fps": fps, "codec": "libx264", "quality": 7,
              "macro_block_size": 8}  # fmt: skip
    with imageio.get_writer(out, **kwargs) as writer:
        for n, image in enumerate(frames, start=1):
            writer.append_data(image)
            if progress is not None:
                progress(n, len(times))
    return len(times)
