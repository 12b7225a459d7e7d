"""The hostile inputs of issue 14, each run as a shapec command in a child process: exit
status, the first line it printed, wall and CPU seconds and peak memory.

Inputs are generated into a temporary folder (up to 50 MB each). The target for every case:
a one-line error (or the right result) in under 10 s and under 1 GB.

    python benchmarks/limits.py
"""

from __future__ import annotations

import sys
import tempfile
from collections.abc import Callable
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))

from bounded import run_bounded

ROOT = Path(__file__).resolve().parents[1]
CROSS = str(ROOT / "examples" / "cross.org")
H = "organism big\n"


def _fill(path: Path, head: str, unit: str, size: int, tail: str = "") -> Path:
    with path.open("w", encoding="utf-8") as fh:
        fh.write(head + unit * ((size - len(head) - len(tail)) // len(unit)) + tail)
    return path


def _pieces(path: Path, n: int) -> Path:
    with path.open("w", encoding="utf-8") as fh:
        fh.write(H + "".join(f"piece p{i} = module\n" for i in range(n)) + "seed { F: p1 }\n")
    return path


def _text(path: Path, text: str) -> Path:
    path.write_text(text, encoding="utf-8")
    return path


def cases(tmp: Path) -> list[tuple[str, Callable[[], list[str]]]]:
    doubling = [f"piece p{i} = module {{ L: p{i - 1} R: p{i - 1} }}\n" for i in range(1, 41)]
    deep = 101_000
    return [
        ("50 MB of 'F: module'", lambda: ["compile", str(_fill(
            tmp / "a.org", H + "seed {\n", "F: module ", 50_000_000, "}\n"))]),
        ("10 MB of 'F: module'", lambda: ["compile", str(_fill(
            tmp / "b.org", H + "seed {\n", "F: module ", 9_999_000, "}\n"))]),
        ("2,000,000 pieces (50 MB)", lambda: ["compile", str(_pieces(tmp / "c.org", 2_000_000))]),
        ("400,000 pieces (9 MB)", lambda: ["compile", str(_pieces(tmp / "d.org", 400_000))]),
        ("chain 1+1+...+1, 990 terms", lambda: ["check", str(_text(
            tmp / "e.org", H + "seed { F: chain " + "+".join(["1"] * 990) + " }\n"))]),
        ("chain 999*999*..., 1000 terms", lambda: ["compile", str(_text(
            tmp / "f.org", H + "seed { F: chain " + "*".join(["999"] * 1000) + " }\n"))]),
        ("chain with a 4,301-digit number", lambda: ["compile", str(_text(
            tmp / "g.org", H + "seed { F: chain " + "9" * 4301 + " }\n"))]),
        (f"{deep:,} nested modules", lambda: ["compile", str(_text(
            tmp / "h.org", H + "seed { F: " + "module { M: " * deep + "module" + " }" * deep
            + " }\n"))]),
        ("2^40 modules by 40 doubling pieces", lambda: ["compile", str(_text(
            tmp / "i.org", H + "piece p0 = module\n" + "".join(doubling) + "seed { F: p40 }\n"))]),
        ("form --robots 99999999999", lambda: ["form", CROSS, "--robots", "99999999999"]),
        ("form --timeout inf", lambda: ["form", CROSS, "--timeout", "inf"]),
        ("sweep --seeds 99999999999", lambda: [
            "sweep", "--organism", CROSS, "--algo", "dam", "--seeds", "99999999999",
            "--out", str(tmp / "s1")]),
        ("sweep --dry-run --seeds 100000000", lambda: [
            "sweep", "--organism", CROSS, "--algo", "dam", "--dry-run", "--seeds", "100000000",
            "--out", str(tmp / "s2")]),
    ]  # fmt: skip


def main() -> int:
    worst = 0.0, 0
    with tempfile.TemporaryDirectory() as folder:
        tmp = Path(folder)
        print(f"{'case':36s} {'exit':>4s} {'wall s':>7s} {'cpu s':>6s} {'MiB':>5s}  first line")
        for name, make in cases(tmp):
            args = make()
            out = run_bounded(args, timeout=300, cwd=tmp)
            line = out.first_line.replace(folder, "TMP")[:90]
            mib = out.peak_bytes / 2**20
            print(f"{name:36s} {out.returncode:4d} {out.seconds:7.2f} {out.cpu_seconds:6.2f} "
                  f"{mib:5.0f}  {line}")  # fmt: skip
            worst = max(worst[0], out.cpu_seconds), max(worst[1], out.peak_bytes)
    print(f"worst: {worst[0]:.2f} CPU s, {worst[1] / 2**20:.0f} MiB")
    return 0


if __name__ == "__main__":
    sys.exit(main())
