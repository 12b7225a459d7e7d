"""Screenshots of the default blueprint in rerun's headless viewer, to check its legibility.

Forms a few runs (DAM with 7, 35 and 500 robots, A* joint and scalable, several organisms with
DAM and A*, a DAM self-repair), opens each recording in a headless viewer on a free port,
moves the time cursor, saves 1600x900 screenshots and
optimises them (palette PNG); then draws the ``shapec render`` frames of the same recordings
(``render-*.png``, no viewer needed), so one command re-takes every picture of
docs/viewer.md. Needs a Vulkan driver; Debian's software one:
``apt-get install -y mesa-vulkan-drivers``.

    python tools/viewer_screenshots.py                  # -> docs/screenshots/*.png (all of them)
    python tools/viewer_screenshots.py --only dam-7     # one case
    python tools/viewer_screenshots.py --rrd RUN.rrd --at 12.5 --out /tmp/shots
"""

from __future__ import annotations

import argparse
import contextlib
import socket
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SIZE = "1600x900"


@dataclass(frozen=True)
class Case:
    """One recording to make and the times (s, or steps) to shoot it at."""

    name: str
    form: tuple[str, ...]  # arguments of `shapec form`
    timeline: str
    times: tuple[float, ...]  # negative: counted back from the end


CASES = (
    Case("dam-7", ("cross", "--algo", "dam", "--robots", "7", "--seed", "1"), "sim_time",
         (20.0, -1)),
    Case("dam-35", ("cross", "--algo", "dam", "--seed", "1"), "sim_time", (20.0, -1)),
    Case("dam-500", ("lizard", "--algo", "dam", "--robots", "500", "--seed", "1",
                     "--timeout", "60"), "sim_time", (-1,)),
    Case("astar-joint", ("tshape", "--algo", "astar", "--seed", "1"), "step", (4, -1)),
    Case("astar-scalable", ("letter", "--algo", "astar", "--planner", "scalable"), "step", (6,)),
    # Several organisms from one swarm: a close-up each (docs/viewer.md, "Several organisms").
    Case("dam-group", ("cross", "tshape", "hshape", "--algo", "dam", "--seed", "0"),
         "sim_time", (30.0, -1)),
    Case("astar-group", ("cross", "tshape", "--algo", "astar"), "step", (30, -1)),
    # Self-repair: three modules drop at 34-36 s; vacancies open until about 50 s.
    Case("dam-repair", ("lizard", "--algo", "dam", "--fault", "drop=3", "--seed", "0"),
         "sim_time", (40.0, -1)),
)  # fmt: skip


def vulkan_available() -> bool:
    """Whether a Vulkan driver is installed (the headless viewer needs one)."""
    icd = [Path("/usr/share/vulkan/icd.d"), Path("/etc/vulkan/icd.d")]
    return any(d.is_dir() and any(d.glob("*.json")) for d in icd)


def free_port() -> int:
    """A TCP port nobody listens on now (so no other viewer is reused)."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def rerun_exe() -> str:
    beside = Path(sys.executable).with_name("rerun")
    return str(beside) if beside.exists() else "rerun"


class HeadlessViewer:
    """A headless rerun viewer on a free port, and a client connected to it."""

    def __init__(self) -> None:
        from rerun.experimental import ViewerClient

        self.port = free_port()
        self.proc = subprocess.Popen(
            [rerun_exe(), "--headless", "--port", str(self.port), "--window-size", SIZE,
             "--hide-welcome-screen"],
            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True,
        )  # fmt: skip
        deadline = time.monotonic() + 60
        while True:
            try:
                self.client = ViewerClient.connect(f"rerun+http://127.0.0.1:{self.port}/proxy")
                self.client.get_state()
                return
            except Exception:  # the viewer is still starting
                if time.monotonic() > deadline or self.proc.poll() is not None:
                    self.stop()
                    raise RuntimeError("the headless rerun viewer did not start") from None
                time.sleep(0.5)

    def shoot(self, rrd: Path, timeline: str, times: list[float], out: list[Path]) -> None:
        """Open ``rrd``, then save one screenshot per time."""
        with contextlib.suppress(Exception):
            self.client.close("all")
        self.client.open(str(rrd.resolve()))
        time.sleep(5)
        for t, png in zip(times, out, strict=True):
            if timeline == "sim_time":
                self.client.set_time(timeline, duration=t, play_state="paused")
            else:
                self.client.set_time(timeline, sequence=int(t), play_state="paused")
            time.sleep(2.5)
            self.client.save_screenshot(str(png.resolve()))
            optimise(png)

    def stop(self) -> None:
        """End the viewer's whole process group: ``rerun`` is a Python wrapper around the viewer
        binary, which outlives a wrapper ended alone and may ignore SIGTERM."""
        from shapec.cli.replay import stop_group

        stop_group(self.proc)


def optimise(png: Path) -> None:
    """Rewrite a screenshot as a 256-colour PNG (a tenth of the size, still legible)."""
    from PIL import Image

    with Image.open(png) as im:
        small = im.convert("RGB").quantize(colors=256, method=Image.Quantize.MEDIANCUT)
    small.save(png, optimize=True)


def end_time(rrd: Path) -> float:
    """The last time of the run's samples (seconds or steps)."""
    from shapec.record.reader import read_playback

    return float(read_playback(rrd).times[-1])


def make_recording(case: Case, folder: Path) -> Path:
    from shapec.shipped import find_example

    rrd = folder / f"{case.name}.rrd"
    source = folder / f"{case.form[0]}.org"
    if not source.exists():  # letter: the bitmap imported first
        found = find_example(case.form[0])
        assert found is not None, case.form[0]
        if found.suffix == ".txt":
            subprocess.run([sys.executable, "-c", "from shapec.cli.main import run; run()",
                            "import", str(found), "-o", str(source)], check=True,
                           stdout=subprocess.DEVNULL)  # fmt: skip
        else:
            source = found
    cmd = [sys.executable, "-c", "from shapec.cli.main import run; run()", "form", str(source),
           *case.form[1:],
           "--quiet", "--record", str(rrd), "--force", "--out", str(folder / "runs")]  # fmt: skip
    subprocess.run(cmd, check=False, stdout=subprocess.DEVNULL)
    if not rrd.is_file():
        raise RuntimeError(f"no recording from: shapec form {' '.join(case.form)}")
    return rrd


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=ROOT / "docs" / "screenshots")
    ap.add_argument("--only", action="append", help="case names (default: all)")
    ap.add_argument("--rrd", type=Path, help="shoot this recording instead of the cases")
    ap.add_argument("--at", type=float, action="append", help="with --rrd: times to shoot")
    ap.add_argument("--timeline", default="sim_time", help="with --rrd: sim_time or step")
    args = ap.parse_args()
    if not vulkan_available():
        sys.exit("no Vulkan driver: apt-get install -y mesa-vulkan-drivers")
    args.out.mkdir(parents=True, exist_ok=True)
    if args.rrd is not None:
        times = args.at or [end_time(args.rrd)]
        pngs = [args.out / f"{args.rrd.stem}-{t:g}.png" for t in times]
        shoot_fresh(args.rrd, args.timeline, times, pngs)
        print("\n".join(map(str, pngs)))
        return
    with tempfile.TemporaryDirectory() as tmp:
        for case in CASES:
            if args.only and case.name not in args.only:
                continue
            rrd = make_recording(case, Path(tmp))
            end = end_time(rrd)
            times = [end if t < 0 else min(t, end) for t in case.times]
            labels = ["end" if t < 0 else f"{t:g}" for t in case.times]
            pngs = [args.out / f"{case.name}-{lab}.png" for lab in labels]
            shoot_fresh(rrd, case.timeline, times, pngs)
            if case.name in RENDERED:  # the same run drawn by shapec render, at the same times
                pngs += render_frames(rrd, case, times, labels, args.out)
            for png in pngs:
                print(f"{png} ({png.stat().st_size // 1024} KiB)")


#: Cases whose recordings are also drawn by ``shapec render`` (docs/viewer.md, "Without the
#: viewer"): the same run and times, so the two pictures can be compared.
RENDERED = ("dam-35", "dam-500", "astar-joint", "dam-group", "astar-group", "dam-repair")


def render_frames(rrd: Path, case: Case, times: list[float], labels: list[str],
                  out: Path) -> list[Path]:  # fmt: skip
    """``shapec render RUN -o render-CASE-LABEL.png --at T`` for each time."""
    pngs = []
    for t, label in zip(times, labels, strict=True):
        png = out / f"render-{case.name}-{label}.png"
        subprocess.run([sys.executable, "-c", "from shapec.cli.main import run; run()", "render",
                        str(rrd), "-o", str(png), "--at", repr(float(t)), "--force"], check=True,
                       stdout=subprocess.DEVNULL)  # fmt: skip
        optimise(png)
        pngs.append(png)
    return pngs


def shoot_fresh(rrd: Path, timeline: str, times: list[float], pngs: list[Path]) -> None:
    """Shoot one recording in a viewer of its own: a viewer keeps the blueprint of the first
    recording of an application id it opened, so a second run would show the first's layout."""
    viewer = HeadlessViewer()
    try:
        viewer.shoot(rrd, timeline, times, pngs)
    finally:
        viewer.stop()


if __name__ == "__main__":
    main()
