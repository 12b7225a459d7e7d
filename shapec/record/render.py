"""Pictures and short animations of a recorded run (``shapec render``), drawn with matplotlib.

A frame shows the arena (walls, obstacles, goal, trails, every robot coloured by its state,
its front marked), a close-up of the goal cluster when the arena is much larger than it, and
the robots per state and modules in place up to the frame's time. Animations are written with
imageio: GIF with Pillow, MP4 with imageio-ffmpeg. Works on a ``Playback``; no rerun here.
"""

from __future__ import annotations

import io
from collections.abc import Iterator
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from shapec.record.playback import Playback

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

#: Ids are written on every robot up to this many robots, on docked ones up to LABEL_DOCKED.
LABEL_ALL = 40
LABEL_DOCKED = 400
#: A close-up of the goal is drawn when the arena is this many times wider than the goal.
ZOOM_RATIO = 2.5
#: Trail samples per robot drawn in one frame (older samples are thinned out).
TRAIL_POINTS = 150
#: States that count as "in place" for the docked curve of grid plans and the labels.
IN_PLACE = ("inorganism", "ongoal", "docked", "organism", "seed")

ANIMATION_SUFFIXES = (".gif", ".mp4")
#: Frame sizes in pixels: GIF frames are held in memory until the file is written.
GIF_SIZE = (960, 540)
VIDEO_SIZE = (1280, 720)
PICTURE_SUFFIXES = (".png",)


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


def robot_outlines(run: Playback, k: int) -> np.ndarray:
    """(N, 5, 2) the robots' squares at sample ``k`` (turned by their heading, if any)."""
    corners = np.array([[0.5, 0.5], [-0.5, 0.5], [-0.5, -0.5], [0.5, -0.5], [0.5, 0.5]]) * (
        0.96 if run.heading is not None else 0.84
    )
    if run.heading is None:
        return run.xy[k][:, None, :] + corners[None]
    c, s = np.cos(run.heading[k])[:, None], np.sin(run.heading[k])[:, None]
    x, y = corners[:, 0][None], corners[:, 1][None]
    return np.stack([c * x - s * y, s * x + c * y], axis=-1) + run.xy[k][:, None, :]


def _noses(run: Playback, k: int) -> np.ndarray:
    """(N, 2, 2) a short bar on each robot's front edge (physics runs)."""
    assert run.heading is not None
    h = run.heading[k]
    front = np.stack([np.cos(h), np.sin(h)], axis=1)
    side = np.stack([-np.sin(h), np.cos(h)], axis=1)
    mid = run.xy[k] + 0.4 * front
    return np.stack([mid - 0.3 * side, mid + 0.3 * side], axis=1)


def _time_text(run: Playback, t: float) -> str:
    return f"t = {t:.1f} s" if run.seconds else f"step {int(t)}"


class _ArenaPanel:
    """One map axes: static shapes drawn once, robots, trails and labels updated per frame."""

    def __init__(self, ax: Axes, run: Playback, box: tuple[float, float, float, float],
                 margin: float, *, trails: bool, labels: str) -> None:  # fmt: skip
        from matplotlib.collections import LineCollection, PolyCollection

        self.ax, self.run, self.labels = ax, run, labels
        ax.set_facecolor("white")
        ax.tick_params(labelsize=7)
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
        self.trails = LineCollection([], lw=0.8) if trails else None
        if self.trails is not None:
            ax.add_collection(self.trails)
        self.robots = PolyCollection([], edgecolors="black", lw=0.5)
        ax.add_collection(self.robots)
        self.noses = LineCollection([], colors="white", lw=1.2)
        ax.add_collection(self.noses)
        self.texts: list[Any] = []
        x0, y0, x1, y1 = box
        ax.set_xlim(x0 - margin, x1 + margin)
        ax.set_ylim(y0 - margin, y1 + margin)
        ax.set_aspect("equal", adjustable="box")

    def update(self, k: int, state_rgb: np.ndarray, placed: np.ndarray) -> None:
        run = self.run
        if self.trails is not None:
            stride = max(1, k // TRAIL_POINTS)
            pts = run.xy[: k + 1 : stride].transpose(1, 0, 2)  # (N, m, 2)
            self.trails.set_segments(list(pts) if k > 0 else [])
            self.trails.set_color([(*c, 0.25) for c in state_rgb])
        self.robots.set_verts(robot_outlines(run, k))
        self.robots.set_facecolor(state_rgb)
        if run.heading is not None:
            self.noses.set_segments(_noses(run, k))
        for text in self.texts:
            text.remove()
        shown = {"all": np.ones(run.robots, bool), "docked": placed}.get(self.labels)
        self.texts = []
        if shown is None:
            return
        for i in np.flatnonzero(shown):
            label = run.labels[i] if i < len(run.labels) else str(i)
            x, y = run.xy[k, i]
            self.texts.append(
                self.ax.text(
                    x, y, label, ha="center", va="center", fontsize=6, color="white",
                    weight="bold", clip_on=True,
                )
            )


class FrameDrawer:
    """Draws frames of one run on one reused figure (``frame(t)`` -> RGB array)."""

    def __init__(self, run: Playback, *, width: int = 1280, height: int = 720) -> None:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        self.run = run
        self.dpi = 100
        self.fig: Figure = plt.figure(figsize=(width / self.dpi, height / self.dpi), dpi=self.dpi)
        self.placed = in_place(run)
        self.docked = docked_counts(run)
        colours = [_colour(c) for c in run.state_colours] or [(0.3, 0.3, 0.8)]
        self.rgb = np.asarray(colours)[np.clip(run.states, 0, len(colours) - 1)]  # (T, N, 3)
        self.goal = run.goal_extent()
        x0, _, x1, _ = run.extent()
        zoom = self.goal is not None and (x1 - x0) > ZOOM_RATIO * (self.goal[2] - self.goal[0] + 2)
        grid = self.fig.add_gridspec(2, 2, width_ratios=[3, 2], height_ratios=[3, 2])
        few = run.robots <= LABEL_ALL
        self.arena = _ArenaPanel(self.fig.add_subplot(grid[:, 0]), run, run.extent(), 0.6,
                                 trails=True, labels="all" if few else "none")  # fmt: skip
        self.arena.ax.set_title("arena", fontsize=10, loc="left")
        self.close: _ArenaPanel | None = None
        if zoom and self.goal is not None:
            self.close = _ArenaPanel(self.fig.add_subplot(grid[0, 1]), run, self.goal, 2.0,
                                     trails=False, labels="docked")  # fmt: skip
            self.close.ax.set_title("organism (goal close-up)", fontsize=10, loc="left")
        self._series_setup(self.fig.add_subplot(grid[1, 1] if zoom else grid[:, 1]))
        self.fig.subplots_adjust(left=0.04, right=0.98, top=0.92, bottom=0.08, wspace=0.12)

    def close_figure(self) -> None:
        import matplotlib.pyplot as plt

        plt.close(self.fig)

    def frame(self, t: float) -> np.ndarray:
        """The frame at time ``t`` as an (H, W, 3) uint8 array."""
        k = self.run.index_at(t)
        now = float(self.run.times[k])
        self.arena.update(k, self.rgb[k], self.placed[k])
        if self.close is not None:
            self.close.update(k, self.rgb[k], self.placed[k])
        for line, y in self.lines:
            line.set_data(self.run.times[: k + 1], y[: k + 1])
        docked = int(self.docked[k])
        goal_n = len(self.run.goal_cells)
        of = f"{docked} of {goal_n} in place" if goal_n else f"{docked} in place"
        self.fig.suptitle(f"{self.run.title}   {_time_text(self.run, now)}   {of}", fontsize=12)
        self.fig.canvas.draw()
        buf = np.asarray(self.fig.canvas.buffer_rgba())  # type: ignore[attr-defined]
        return np.ascontiguousarray(buf[:, :, :3])

    def _series_setup(self, ax: Axes) -> None:
        run = self.run
        ax.tick_params(labelsize=7)
        self.lines: list[tuple[Any, np.ndarray]] = []
        for s, name in enumerate(run.state_names):
            counts = (run.states == s).sum(axis=1)
            if counts.any():
                (line,) = ax.plot([], [], color=_colour(run.state_colours[s]), lw=1.2, label=name)
                self.lines.append((line, counts))
        (line,) = ax.plot([], [], color="black", lw=2.0, ls="--", label="in place")
        self.lines.append((line, self.docked))
        ax.set_xlim(float(run.times[0]), max(float(run.times[-1]), float(run.times[0]) + 1e-9))
        ax.set_ylim(0, run.robots * 1.05 + 0.5)
        ax.set_xlabel("simulated time (s)" if run.seconds else "plan step", fontsize=8)
        ax.set_ylabel("robots", fontsize=8)
        ax.legend(fontsize=7, loc="upper right", ncol=2, framealpha=0.85)
        ax.grid(alpha=0.3)


def frame_times(run: Playback, fps: int, length: float) -> np.ndarray:
    """The times of an animation's frames: the whole run in ``length`` seconds at ``fps``,
    every sample once at most (a short plan gets one frame per step)."""
    start, end = float(run.times[0]), float(run.times[-1])
    frames = max(2, min(len(run.times), round(fps * length)))
    return np.linspace(start, end, frames)


def render_png(run: Playback, t: float) -> bytes:
    """The frame at time ``t`` as PNG bytes."""
    drawer = FrameDrawer(run)
    try:
        drawer.frame(t)
        buf = io.BytesIO()
        drawer.fig.savefig(buf, format="png", dpi=drawer.dpi)
        return buf.getvalue()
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


def write_animation(
    run: Playback, out: Path, *, fps: int, length: float, progress: Any = None
) -> int:
    """Write a GIF or MP4 of the run to ``out`` (a path the caller then renames into place);
    returns the number of frames. ``progress(done, total)`` is called after each frame."""
    import imageio.v2 as imageio

    times = frame_times(run, fps, length)
    kwargs: dict[str, Any]
    gif = out.suffix.lower() == ".gif"
    size = GIF_SIZE if gif else VIDEO_SIZE
    if gif:
        kwargs = {"format": "GIF", "duration": 1000.0 / fps, "loop": 0}  # ms per frame
    else:
        kwargs = {"format": "FFMPEG", "fps": fps, "codec": "libx264", "quality": 7,
                  "macro_block_size": 8}  # fmt: skip
    with imageio.get_writer(out, **kwargs) as writer:
        for n, image in enumerate(iter_frames(run, times, size), start=1):
            writer.append_data(image)
            if progress is not None:
                progress(n, len(times))
    return len(times)
