"""A* lowering: the goal cluster (lattice cells relative to the seed) and its placement in a map."""

from __future__ import annotations

from shapec.compiler.ir import Organism
from shapec.lattice import Cell

ROTATIONS = (0, 90, 180, 270)


def goal_cluster(org: Organism) -> list[Cell]:
    """The organism's cells relative to the seed, by module id (the seed first, at (0, 0))."""
    return org.cells()


def rotate(cell: Cell, degrees: int) -> Cell:
    """Rotate a cell counter-clockwise about the origin by a multiple of 90 degrees."""
    if degrees % 90:
        raise ValueError(f"rotation must be a multiple of 90 degrees, got {degrees}")
    x, y = cell
    for _ in range((degrees // 90) % 4):
        x, y = -y, x
    return x, y


def place(cells: list[Cell], at: Cell, rotation: int = 0) -> list[Cell]:
    """The cluster rotated about the seed by ``rotation`` degrees, the seed put on ``at``."""
    return [(at[0] + rx, at[1] + ry) for rx, ry in (rotate(c, rotation) for c in cells)]
