"""Write the drawn shapes of ``benchmarks/formability.py`` into ``benchmarks/data/``.

Each shape is made by a short rule (a spiral walk, a recursive H, a 5 x 5 font on a base
line, a mesh, a tree), so the files can be re-made and checked: ``python
benchmarks/make_shapes.py`` rewrites them. The shapes of ``ASIDE`` were not looked at while
the decision and the repairs were tuned.
"""

from __future__ import annotations

import sys
from pathlib import Path

from shapec.lattice import Cell

DATA = Path(__file__).parent / "data" / "drawn"

FONT = {  # 5 x 5 capitals, stroke one cell wide, edge-connected, rows top to bottom
    "A": ["#####", "#...#", "#####", "#...#", "#...#"],
    "B": ["####.", "#..#.", "#####", "#...#", "#####"],
    "C": ["#####", "#....", "#....", "#....", "#####"],
    "D": ["####.", "#..##", "#...#", "#..##", "####."],
    "E": ["#####", "#....", "####.", "#....", "#####"],
    "G": ["#####", "#....", "#.###", "#...#", "#####"],
    "H": ["#...#", "#...#", "#####", "#...#", "#...#"],
    "M": ["#####", "#.#.#", "#.#.#", "#...#", "#...#"],
    "N": ["###.#", "#.#.#", "#.#.#", "#.#.#", "#.###"],
    "O": ["#####", "#...#", "#...#", "#...#", "#####"],
    "P": ["#####", "#...#", "#####", "#....", "#...."],
    "Q": ["#####", "#...#", "#...#", "#..##", "#####"],
    "R": ["####.", "#..#.", "#####", "#..#.", "#...#"],
    "S": ["#####", "#....", "#####", "....#", "#####"],
    "W": ["#...#", "#...#", "#.#.#", "#.#.#", "#####"],
}


def draw(cells: set[Cell], seed: Cell | None = None) -> str:
    """The bitmap text: rows top (largest y) to bottom, '#' drawn, '@' the seed."""
    xs, ys = [c[0] for c in cells], [c[1] for c in cells]
    rows = []
    for y in range(max(ys), min(ys) - 1, -1):
        row = "".join(
            "@" if (x, y) == seed else "#" if (x, y) in cells else "."
            for x in range(min(xs), max(xs) + 1)
        )
        rows.append(row)
    return "\n".join(rows) + "\n"


def spiral(n: int, arm: int = 2) -> set[Cell]:
    """A square spiral path of ``n`` cells from its inner end, corridors one cell wide."""
    cells: set[Cell] = set()
    x = y = 0
    d, length = 0, arm
    steps = [(1, 0), (0, -1), (-1, 0), (0, 1)]
    cells.add((x, y))
    while len(cells) < n:
        for _ in range(length):
            if len(cells) >= n:
                break
            x, y = x + steps[d][0], y + steps[d][1]
            cells.add((x, y))
        d = (d + 1) % 4
        if d % 2 == 0:
            length += arm
    return cells


def htree(level: int, a: int, b: int) -> set[Cell]:
    """An H-tree: a horizontal bar (half-length ``a``), vertical bars (half-length ``b``) at
    its ends, and at each of their four tips an H of half the width and one less height, so
    that the outer vertical bars of the H's above and below a tip's bar end face each other
    across one empty cell."""
    cells: set[Cell] = set()

    def h(cx: int, cy: int, a: int, b: int, k: int) -> None:
        cells.update((x, cy) for x in range(cx - a, cx + a + 1))
        for x in (cx - a, cx + a):
            cells.update((x, y) for y in range(cy - b, cy + b + 1))
        if k > 1:
            for tx in (cx - a, cx + a):
                for ty in (cy - b, cy + b):
                    h(tx, ty, a // 2, b - 1, k - 1)

    h(0, 0, a, b, level)
    return cells


def word(text: str, gap: int = 1, base: bool = True) -> set[Cell]:
    """Capitals of ``FONT`` one ``gap`` apart, standing on a base line below them."""
    cells: set[Cell] = set()
    x0 = 0
    for ch in text:
        for r, row in enumerate(FONT[ch]):
            for c, mark in enumerate(row):
                if mark == "#":
                    cells.add((x0 + c, -r))
        x0 += 5 + gap
    if base:
        for x in range(-1, x0 - gap + 1):
            cells.add((x, -5))
    return cells


def mesh(w: int, h: int, step: int = 3) -> set[Cell]:
    """A ``w`` x ``h`` block with one-cell holes every ``step`` cells."""
    return {
        (x, y)
        for x in range(w)
        for y in range(h)
        if not (x % step == 1 and y % step == 1)
    }


def comb_tree(levels: int, span: int) -> set[Cell]:
    """A tree of one-wide branches: a trunk, branches off it, twigs off the branches."""
    cells: set[Cell] = set()

    def branch(x: int, y: int, dx: int, dy: int, n: int, k: int) -> None:
        for i in range(n):
            cells.add((x + dx * i, y + dy * i))
            if k > 1 and i % 4 == 2:
                ox, oy = dy, dx
                branch(x + dx * i + ox, y + dy * i + oy, ox, oy, n // 2, k - 1)
                branch(x + dx * i - ox, y + dy * i - oy, -ox, -oy, n // 2, k - 1)

    branch(0, 0, 0, 1, span, levels)
    return cells


def ring(w: int, h: int, thick: int) -> set[Cell]:
    """A rectangular ring ``thick`` cells wide (a counter no robot can leave once closed)."""
    return {
        (x, y)
        for x in range(w)
        for y in range(h)
        if x < thick or y < thick or x >= w - thick or y >= h - thick
    }


SHAPES = {
    "spiral287": lambda: spiral(287),
    "htree225": lambda: htree(2, 12, 8),
    "letters225": lambda: word("HOPEDBARS"),
    "mesh": lambda: mesh(20, 20),
    "twigs": lambda: comb_tree(3, 40),
    "ring2": lambda: ring(16, 12, 2),
}
ASIDE = {
    "spiral_wide": lambda: spiral(600, 4),
    "htree_big": lambda: htree(3, 24, 12),
    "letters_cmq": lambda: word("COMBQWGN"),
    "mesh_big": lambda: mesh(36, 30, 4),
    "ring_big": lambda: ring(40, 30, 3),
}


def connected(cells: set[Cell]) -> bool:
    """Are the cells one piece through edges?"""
    todo, seen = [next(iter(cells))], set()
    while todo:
        x, y = todo.pop()
        if (x, y) in seen:
            continue
        seen.add((x, y))
        todo += [n for n in ((x + 1, y), (x - 1, y), (x, y + 1), (x, y - 1)) if n in cells]
    return len(seen) == len(cells)


def main() -> None:
    DATA.mkdir(exist_ok=True)
    for name, make in {**SHAPES, **ASIDE}.items():
        cells = make()
        assert connected(cells), name
        (DATA / f"{name}.txt").write_text(draw(cells))
        print(f"{name:14} {len(cells):6,} cells", file=sys.stdout)


if __name__ == "__main__":
    main()
