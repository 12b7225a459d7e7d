"""How long ``shapec render`` takes: a GIF of a DAM run and of an A* plan, PNG frames.

Forms the runs (DAM Cross, seed 1, rule Five = 35 robots; A* Tshape, 6 robots), records them,
then times in this one process: drawing one frame the way ``render`` does now (the still parts
kept as a background, only the moving artists redrawn) against a full redraw of the same
figure (what every frame cost before), the whole GIF at the default length (10 s at 10 fps,
100 frames, fixed palette), and a PNG. Timings are wall seconds on a shared machine: compare
the two frame costs of one run, not runs of different days.

    python benchmarks/render.py [--frames 40] [--seed 1]
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from shapec.record.reader import read_playback
from shapec.record.render import FrameDrawer, frame_times, render_png, write_animation


def form(args: list[str], folder: Path) -> Path:
    rrd = folder / f"{args[0]}-{args[2]}.rrd"
    cmd = [sys.executable, "-c", "from shapec.cli.main import run; run()", "form", *args,
           "--quiet", "--record", str(rrd), "--force", "--out", str(folder / "runs")]  # fmt: skip
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL)
    return rrd


def frame_costs(rrd: Path, frames: int) -> tuple[float, float]:
    """(ms a blitted frame, ms a full redraw) over ``frames`` frames of the 960 x 540 GIF."""
    run = read_playback(rrd)
    times = np.linspace(float(run.times[0]), float(run.times[-1]), frames)
    drawer = FrameDrawer(run, width=960, height=540)
    try:
        drawer.frame(float(times[0]))  # the background is drawn once, outside the timing
        t0 = time.perf_counter()
        for t in times:
            drawer.frame(float(t))
        blit = (time.perf_counter() - t0) / frames
        t0 = time.perf_counter()
        for t in times:
            drawer.frame(float(t))
            drawer.fig.canvas.draw()  # the old way: every artist, ticks and legend again
        full = (time.perf_counter() - t0) / frames - blit
    finally:
        drawer.close_figure()
    return 1000 * blit, 1000 * full


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--frames", type=int, default=40)
    ap.add_argument("--seed", type=int, default=1)
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        cases = {
            "DAM cross, 35 robots": form(["cross", "--algo", "dam", "--seed", str(args.seed)],
                                         folder),
            "A* tshape, 6 robots": form(["tshape", "--algo", "astar", "--seed",
                                         str(args.seed)], folder),
        }  # fmt: skip
        print(f"{'run':24s} {'frame ms':>9s} {'full redraw ms':>15s} {'ratio':>6s} "
              f"{'GIF s':>6s} {'frames':>6s} {'PNG s':>6s}")  # fmt: skip
        for name, rrd in cases.items():
            blit, full = frame_costs(rrd, args.frames)
            run = read_playback(rrd)
            t0 = time.perf_counter()
            n = write_animation(run, folder / "x.gif", fps=10, length=10.0)
            gif = time.perf_counter() - t0
            t0 = time.perf_counter()
            render_png(run, float(run.times[-1]))
            png = time.perf_counter() - t0
            assert n == len(frame_times(run, 10, 10.0))
            print(f"{name:24s} {blit:9.1f} {full:15.1f} {full / blit:6.1f} {gif:6.2f} {n:6d} "
                  f"{png:6.2f}")  # fmt: skip


if __name__ == "__main__":
    main()
