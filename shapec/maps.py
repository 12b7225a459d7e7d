"""MovingAI grid maps (``.map``) and scenarios (``.scen``): reading, writing, empty arenas.

Coordinate convention (one for every grid planner in shapec): a ``GridMap`` cell is ``(x, y)``
with **x = column** (0 at the left) and **y = row counted from the top** (0 = the first map
line), exactly as MovingAI files and published MAPF solvers write them; ``blocked[y, x]`` is
True where the cell is an obstacle. Organisms, in contrast, live on a lattice with y pointing
*up* (``shapec.lattice``); ``shapec.formers.astar.problem.place_goal`` flips the organism's y
when it puts the goal cluster into a map, so an organism drawn with row 0 at the top looks the
right way up.

Map characters (MovingAI): ``.``, ``G`` and ``S`` are passable; ``@``, ``O``, ``T`` and ``W``
are blocked. Anything else, a wrong header or a wrong row length is a ``SourceError`` naming
``FILE:LINE:COL``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from shapec.errors import ShapecError, SourceError, Span
from shapec.lattice import Cell
from shapec.ranges import MAX_SIDE  # the widest and tallest map, in cells
from shapec.textfile import read_text

FREE_CHARS = frozenset(".GS")
BLOCKED_CHARS = frozenset("@OTW")


@dataclass(frozen=True, eq=False)
class GridMap:
    """A 4-connected grid; ``blocked[y, x]`` (y = row from the top) is True on obstacles."""

    blocked: np.ndarray
    name: str = "arena"

    @property
    def height(self) -> int:
        return int(self.blocked.shape[0])

    @property
    def width(self) -> int:
        return int(self.blocked.shape[1])

    @classmethod
    def empty(cls, width: int, height: int, name: str = "arena") -> GridMap:
        """An obstacle-free arena of ``width`` x ``height`` cells."""
        return cls(np.zeros((height, width), dtype=bool), name)

    def inside(self, cell: Cell) -> bool:
        x, y = cell
        return 0 <= x < self.width and 0 <= y < self.height

    def free(self, cell: Cell) -> bool:
        """True when ``cell`` is on the map and not an obstacle."""
        return self.inside(cell) and not bool(self.blocked[cell[1], cell[0]])

    def obstacle_cells(self) -> np.ndarray:
        """All blocked cells as a (k, 2) int array of (x, y)."""
        ys, xs = np.nonzero(self.blocked)
        return np.stack([xs, ys], axis=1).astype(np.int64)

    def centre(self) -> Cell:
        return self.width // 2, self.height // 2


@dataclass(frozen=True)
class ScenEntry:
    """One scenario line: a start and a goal cell in map coordinates, plus its bucket."""

    bucket: int
    map_name: str
    map_width: int
    map_height: int
    start: Cell
    goal: Cell
    optimal_length: float
    line: int = 0  # the 1-based line of the file it came from (blank lines are skipped)


def _err(message: str, path: Path, text: str, line: int, col: int = 1) -> SourceError:
    return SourceError(message, Span(line, col), path=path, text=text)


def _read_text(path: Path) -> str:
    return read_text(path)


def _header_int(lines: list[str], k: int, key: str, path: Path, text: str) -> int:
    if k >= len(lines):
        raise _err(f"missing '{key} N' header line", path, text, len(lines) or 1)
    parts = lines[k].split()
    digits = parts[1] if len(parts) == 2 else ""
    # ASCII digits only ('²'.isdigit() is true), and the size checked before int() and zeros()
    if parts[:1] != [key] or not (digits.isascii() and digits.isdigit()) or not digits.strip("0"):
        raise _err(f"expected '{key} N' with N a positive integer", path, text, k + 1)
    if len(digits) > 6 or int(digits) > MAX_SIDE:
        shown = digits if len(digits) <= 24 else f"a number of {len(digits):,} digits"
        way = {"width": "wide", "height": "high"}[key]
        raise _err(f"{key} {shown}: a map is at most {MAX_SIDE:,} cells {way}", path, text, k + 1)
    return int(digits)


def parse_map(text: str, path: Path | str = "<string>") -> GridMap:
    """Parse MovingAI map text (``type``, ``height``, ``width``, ``map`` then the rows)."""
    path = Path(path)
    lines = text.splitlines()
    if not lines or not lines[0].startswith("type"):
        raise _err("expected a MovingAI map starting with 'type octile'", path, text, 1)
    height = _header_int(lines, 1, "height", path, text)
    width = _header_int(lines, 2, "width", path, text)
    if len(lines) < 4 or lines[3].strip() != "map":
        raise _err("expected the line 'map' before the grid rows", path, text, min(4, len(lines)))
    rows = lines[4:]
    while rows and not rows[-1].strip():
        rows.pop()
    if len(rows) != height:
        line = 5 + min(len(rows), height)
        raise _err(f"the header says {height} rows, the file has {len(rows)}", path, text, line)
    blocked = np.zeros((height, width), dtype=bool)
    for y, row in enumerate(rows):
        line = 5 + y
        row = row.rstrip("\r")
        if len(row) != width:
            raise _err(
                f"row {y} has {len(row)} cells, the header says {width}",
                path,
                text,
                line,
                min(len(row), width) + 1,
            )
        for x, ch in enumerate(row):
            if ch in BLOCKED_CHARS:
                blocked[y, x] = True
            elif ch not in FREE_CHARS:
                raise _err(
                    f"unknown map character {ch!r} (free: . G S; blocked: @ O T W)",
                    path,
                    text,
                    line,
                    x + 1,
                )
    return GridMap(blocked, path.stem)


def read_map(path: Path | str) -> GridMap:
    """Read a MovingAI ``.map`` file; errors name ``FILE:LINE:COL``."""
    path = Path(path)
    return parse_map(_read_text(path), path)


def map_text(grid: GridMap) -> str:
    """The map in MovingAI format (obstacles as ``@``)."""
    rows = ["".join("@" if b else "." for b in row) for row in grid.blocked]
    return f"type octile\nheight {grid.height}\nwidth {grid.width}\nmap\n" + "\n".join(rows) + "\n"


def parse_scen(text: str, path: Path | str = "<string>") -> list[ScenEntry]:
    """Parse MovingAI scenario text: ``version 1`` then tab-separated lines of 9 fields."""
    path = Path(path)
    entries: list[ScenEntry] = []
    for k, raw in enumerate(text.splitlines(), start=1):
        line = raw.strip()
        if not line or (k == 1 and line.startswith("version")):
            continue
        parts = line.split("\t") if "\t" in line else line.split()
        if len(parts) != 9:
            raise _err(
                f"expected 9 fields (bucket map width height sx sy gx gy length), got {len(parts)}",
                path,
                text,
                k,
            )
        try:
            bucket, w, h, sx, sy, gx, gy = (int(parts[i]) for i in (0, 2, 3, 4, 5, 6, 7))
            length = float(parts[8])
        except ValueError:
            raise _err("a scenario field is not a number", path, text, k) from None
        if not math.isfinite(length) or length < 0:
            raise _err(
                f"the optimal length is {parts[8]!r}: a finite number at least 0",
                path,
                text,
                k,
            )
        entries.append(ScenEntry(bucket, parts[1], w, h, (sx, sy), (gx, gy), length, k))
    if not entries:
        raise _err("the scenario has no entries", path, text, 1)
    return entries


def read_scen(path: Path | str) -> list[ScenEntry]:
    """Read a MovingAI ``.scen`` file; errors name ``FILE:LINE``."""
    path = Path(path)
    return parse_scen(_read_text(path), path)


def scen_text(entries: list[ScenEntry]) -> str:
    """Entries in MovingAI scenario format."""
    out = ["version 1"]
    for e in entries:
        out.append(
            f"{e.bucket}\t{e.map_name}\t{e.map_width}\t{e.map_height}\t"
            f"{e.start[0]}\t{e.start[1]}\t{e.goal[0]}\t{e.goal[1]}\t{e.optimal_length:.8f}"
        )
    return "\n".join(out) + "\n"


def check_scen_fits(entries: list[ScenEntry], grid: GridMap, path: Path | str) -> None:
    """Raise a ShapecError naming the line when a scenario's cells fall off or onto obstacles."""
    for e in entries:
        for what, cell in (("start", e.start), ("goal", e.goal)):
            if not grid.inside(cell):
                raise ShapecError(
                    f"{path}:{e.line}: error: {what} {cell} is off the "
                    f"{grid.width}x{grid.height} map"
                )
            if not grid.free(cell):
                raise ShapecError(f"{path}:{e.line}: error: {what} {cell} is on an obstacle")


def random_map(width: int, height: int, obstacle_ratio: float, rng: np.random.Generator) -> GridMap:
    """A random map with about ``obstacle_ratio`` blocked cells whose free space is connected.

    Obstacles are drawn one at a time and kept only where they do not cut the free space,
    so every free cell reaches every other (the scalable planner is complete on such maps).
    """
    from scipy import ndimage

    blocked = np.zeros((height, width), dtype=bool)
    target = round(obstacle_ratio * width * height)
    order = rng.permutation(width * height)
    placed = 0
    for flat in order:
        if placed >= target:
            break
        y, x = divmod(int(flat), width)
        blocked[y, x] = True
        _, n = ndimage.label(~blocked)  # 4-connected components of the free space
        if n > 1:
            blocked[y, x] = False
            continue
        placed += 1
    return GridMap(blocked, f"random-{width}-{height}-{round(obstacle_ratio * 100)}")
