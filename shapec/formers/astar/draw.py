"""ASCII drawings of grid plans, as the thesis printed its cluster steps.

Map rows are printed top to bottom (row 0 first), so an organism placed with
``problem.place_goal`` appears upright. Legend: ``#`` obstacle, ``.`` free, ``+`` empty goal
cell, ``o`` robot off the goal, ``O`` robot on a goal cell, ``*`` robot that moved this step.
"""

from __future__ import annotations

from collections.abc import Iterable

import numpy as np

from shapec.lattice import Cell
from shapec.maps import GridMap

LEGEND = "# obstacle  . free  + goal  o robot  O robot on goal  * robot that just moved"


def window(cells: Iterable[Cell], grid: GridMap, margin: int = 1) -> tuple[int, int, int, int]:
    """The bounding box (x0, y0, x1, y1), inclusive, of ``cells`` plus a margin, on the map."""
    a = np.array(list(cells), dtype=np.int64).reshape(-1, 2)
    if a.size == 0:
        return 0, 0, grid.width - 1, grid.height - 1
    x0, y0 = np.maximum(a.min(axis=0) - margin, 0)
    x1 = min(int(a[:, 0].max()) + margin, grid.width - 1)
    y1 = min(int(a[:, 1].max()) + margin, grid.height - 1)
    return int(x0), int(y0), x1, y1


def draw(
    grid: GridMap,
    robots: Iterable[Cell],
    goals: Iterable[Cell],
    moved: Iterable[Cell] = (),
    box: tuple[int, int, int, int] | None = None,
) -> str:
    """One layout as text, cropped to ``box`` (default: the whole map)."""
    x0, y0, x1, y1 = box if box is not None else (0, 0, grid.width - 1, grid.height - 1)
    goal_set = {tuple(g) for g in goals}
    robot_set = {tuple(r) for r in robots}
    moved_set = {tuple(m) for m in moved}
    lines = []
    for y in range(y0, y1 + 1):
        row = []
        for x in range(x0, x1 + 1):
            c = (x, y)
            if c in moved_set:
                ch = "*"
            elif c in robot_set:
                ch = "O" if c in goal_set else "o"
            elif grid.blocked[y, x]:
                ch = "#"
            elif c in goal_set:
                ch = "+"
            else:
                ch = "."
            row.append(ch)
        lines.append("".join(row))
    return "\n".join(lines)
