"""ASCII bitmap -> organism source: draw a shape with ``#``, get a module tree for it.

``#`` is a module, ``@`` a module that is the seed (optional), ``.`` or a space is empty;
north is up. Without ``@`` the seed is a central cell (least BFS eccentricity among the
cells nearest the centroid). The tree is a breadth-first spanning tree from the seed, so
every module's branch is as short as the shape allows; among equally short parents a
module prefers one whose approach cell (beyond it) is not nearer the seed, then the one it
continues straight from, which keeps runs long (``chain k``). ``ray_tree`` is the other
candidate ``shapec import`` tries: chains that run straight out to the shape's edge.
"""

from __future__ import annotations

import heapq
import re
from collections import deque
from collections.abc import Callable
from pathlib import Path

from shapec.dsl.check import KEYWORDS
from shapec.dsl.format import format_ast
from shapec.dsl.fromtree import file_from_tree
from shapec.dsl.tree import TreeNode
from shapec.errors import SourceError, Span
from shapec.lattice import DIRECTIONS, Cell

MODULE, SEED, EMPTY = "#", "@", ". "
SEED_LETTERS = "FRBL"  # side index 0..3 on the seed
CHILD_LETTERS = {1: "R", 2: "M", 3: "L"}  # side index on a docked module (0 is its front)
#: Written (recruitment) order of a module's children: left to right.
ORDER = {"F": 0, "R": 1, "B": 2, "L": 3}
CHILD_ORDER = {"L": 0, "M": 1, "R": 2}
CANDIDATES = 16  # cells near the centroid tried as the seed


def read_bitmap(text: str, path: str | Path) -> tuple[dict[Cell, Span], Cell | None]:
    """The drawn cells (x right, y up) with their places in the file, and the ``@`` cell."""
    cells: dict[Cell, Span] = {}
    seed: Cell | None = None
    for row, line in enumerate(text.splitlines()):
        for col, ch in enumerate(line.rstrip("\r")):
            span = Span(row + 1, col + 1, row + 1, col + 2)
            if ch in EMPTY:
                continue
            if ch not in MODULE + SEED:
                raise SourceError(
                    f"unexpected character {ch!r}: draw modules with '#', the seed (optional) "
                    "with '@', and leave empty cells as '.' or spaces",
                    span,
                ).with_source(path, text)
            cell = (col, -row)
            if ch == SEED:
                if seed is not None:
                    raise SourceError("a second '@': mark at most one seed", span).with_source(
                        path, text
                    )
                seed = cell
            cells[cell] = span
    if not cells:
        raise SourceError("the bitmap has no '#' cells", Span(1, 1), path=path, text=text)
    return cells, seed


def _neighbours(cell: Cell) -> list[tuple[int, Cell]]:
    return [(d, (cell[0] + dx, cell[1] + dy)) for d, (dx, dy) in enumerate(DIRECTIONS)]


def _distances(cells: dict[Cell, Span] | set[Cell], start: Cell) -> dict[Cell, int]:
    dist = {start: 0}
    queue = deque([start])
    while queue:
        c = queue.popleft()
        for _, n in _neighbours(c):
            if n in cells and n not in dist:
                dist[n] = dist[c] + 1
                queue.append(n)
    return dist


def central_cell(cells: dict[Cell, Span]) -> Cell:
    """A cell of least eccentricity among the few nearest the centroid (ties: top-left)."""
    cx = sum(x for x, _ in cells) / len(cells)
    cy = sum(y for _, y in cells) / len(cells)
    near = sorted(cells, key=lambda c: ((c[0] - cx) ** 2 + (c[1] - cy) ** 2, -c[1], c[0]))
    best = near[0]
    best_ecc = max(_distances(cells, best).values())
    for cand in near[1:CANDIDATES]:
        ecc = max(_distances(cells, cand).values())
        if ecc < best_ecc:
            best, best_ecc = cand, ecc
    return best


def _components(cells: set[Cell]) -> int:
    left, count = set(cells), 0
    while left:
        count += 1
        left -= set(_distances(left, next(iter(left))))
    return count


def spanning_tree(cells: dict[Cell, Span], seed: Cell, path: str | Path, text: str) -> TreeNode:
    """The BFS spanning tree from ``seed`` as a ``TreeNode`` (children left to right)."""
    heading = {seed: 0}
    entered: dict[Cell, int | None] = {seed: None}  # world direction each cell was entered by
    parent: dict[Cell, tuple[Cell, str]] = {}
    order = [seed]
    layer = [seed]
    while layer:
        nxt: dict[Cell, list[tuple[int, Cell]]] = {}
        for p in layer:
            for d, c in _neighbours(p):
                if c in cells and c not in heading:
                    nxt.setdefault(c, []).append((d, p))
        for c, options in sorted(nxt.items(), key=lambda kv: (-kv[0][1], kv[0][0])):
            # Prefer a parent whose approach cell (beyond c) is not in an earlier layer, so a
            # robot can still come in straight; then continuing straight (a run on M).
            def rank(option: tuple[int, Cell], c: Cell = c) -> tuple[bool, bool]:
                d, p = option
                beyond = (2 * c[0] - p[0], 2 * c[1] - p[1])
                return beyond in heading, entered[p] != d

            d, p = min(options, key=rank)
            side = (d - heading[p]) % 4
            letter = SEED_LETTERS[side] if p == seed else CHILD_LETTERS[side]
            parent[c] = (p, letter)
            heading[c] = (d + 2) % 4
            entered[c] = d
            order.append(c)
        layer = sorted(nxt, key=lambda c: (-c[1], c[0]))
    if len(order) < len(cells):
        lost = min(set(cells) - set(heading), key=lambda c: (-c[1], c[0]))
        seed_at = cells[seed]
        raise SourceError(
            f"the bitmap is not connected ({_components(set(cells))} separate pieces): this "
            f"cell cannot be reached from the seed at line {seed_at.line}, column "
            f"{seed_at.column}",
            cells[lost],
        ).with_source(path, text)
    return _tree(cells, seed, order, parent)


def _tree(
    cells: dict[Cell, Span], seed: Cell, order: list[Cell], parent: dict[Cell, tuple[Cell, str]]
) -> TreeNode:
    """``TreeNode``s from parent links (``order``: parents before children)."""
    kids: dict[Cell, list[tuple[str, TreeNode]]] = {c: [] for c in order}
    node: dict[Cell, TreeNode] = {}
    for c in reversed(order):
        rank = ORDER if c == seed else CHILD_ORDER
        children = tuple(sorted(kids[c], key=lambda sc: rank[sc[0]]))
        node[c] = TreeNode(children=children, span=cells[c])
        if c in parent:
            p, letter = parent[c]
            kids[p].append((letter, node[c]))
    return node[seed]


def ray_tree(cells: dict[Cell, Span], seed: Cell, path: str | Path, text: str) -> TreeNode:
    """A spanning tree in which, wherever the shape allows, a module's straight line out
    (away from its parent) holds only its own chain on M and then nothing: a square drives
    straight in from open space whatever else is docked, in any recruitment order.

    Grown from the seed: a module claims, on each free side, the whole run of cells out to
    the shape's edge as a chain, if nothing of the shape lies beyond it on that line and no
    cell of it is taken. Cells left over join a neighbour in the tree (breadth first) and
    claim runs from there.
    """
    _check_connected(cells, seed, path, text)
    # Per row and column: where the last run towards each direction starts.
    rows: dict[int, list[int]] = {}
    cols: dict[int, list[int]] = {}
    for x, y in cells:
        rows.setdefault(y, []).append(x)
        cols.setdefault(x, []).append(y)
    edge: dict[tuple[int, int], int] = {}  # (direction, line) -> first coordinate of its last run
    for lines, lo_dir, hi_dir in ((rows, 3, 1), (cols, 2, 0)):
        for line, values in lines.items():
            values.sort()
            hi = len(values) - 1
            while hi > 0 and values[hi - 1] == values[hi] - 1:
                hi -= 1
            lo = 0
            while lo < len(values) - 1 and values[lo + 1] == values[lo] + 1:
                lo += 1
            edge[(hi_dir, line)] = values[hi]
            edge[(lo_dir, line)] = values[lo]

    def opens(c: Cell, d: int) -> bool:  # nothing of the shape beyond c's run towards d
        x, y = c
        return {0: lambda: y >= edge[(0, x)], 1: lambda: x >= edge[(1, y)],
                2: lambda: y <= edge[(2, x)], 3: lambda: x <= edge[(3, y)]}[d]()  # fmt: skip

    heading = {seed: 0}
    entered: dict[Cell, int] = {}
    parent: dict[Cell, tuple[Cell, str]] = {}
    order = [seed]

    frontier: list[tuple[int, int, int, Cell, Cell]] = []  # cells touching the tree

    def attach(c: Cell, p: Cell, d: int) -> None:
        side = (d - heading[p]) % 4
        parent[c] = (p, SEED_LETTERS[side] if p == seed else CHILD_LETTERS[side])
        heading[c], entered[c] = (d + 2) % 4, d
        order.append(c)
        queue.append(c)
        for e, n in _neighbours(c):
            if n in cells and n not in heading:
                heapq.heappush(frontier, (-n[1], n[0], e, n, c))

    def claim(p: Cell, d: int) -> bool:
        dx, dy = DIRECTIONS[d]
        run, c = [], (p[0] + dx, p[1] + dy)
        while c in cells:
            if c in heading:
                return False
            run.append(c)
            c = (c[0] + dx, c[1] + dy)
        if not run or not opens(run[0], d):
            return False
        for q in run:
            attach(q, p, d)
            p = q
        return True

    queue: deque[Cell] = deque([seed])
    for d, n in _neighbours(seed):
        if n in cells:
            heapq.heappush(frontier, (-n[1], n[0], d, n, seed))
    while len(order) < len(cells):
        while queue:
            p = queue.popleft()
            for d in range(4):
                if p == seed or d != (entered[p] + 2) % 4:
                    claim(p, d)
        while frontier:  # a cell no run reaches: join it where it touches the tree
            c = heapq.heappop(frontier)[3]
            if c in heading:
                continue
            # Best parent: the line on from c leaves the shape soon, or at least is not taken.
            options = [((c[0] - p[0], c[1] - p[1]), p) for _, p in _neighbours(c) if p in heading]
            d, p = min(
                ((DIRECTIONS.index(step), p) for step, p in options),
                key=lambda dp: (
                    (c[0] + DIRECTIONS[dp[0]][0], c[1] + DIRECTIONS[dp[0]][1]) in heading,
                    not opens(c, dp[0]),
                    dp[0],
                ),
            )
            attach(c, p, d)
            break
    return _tree(cells, seed, order, parent)


def _check_connected(cells: dict[Cell, Span], seed: Cell, path: str | Path, text: str) -> None:
    if len(_distances(cells, seed)) < len(cells):
        spanning_tree(cells, seed, path, text)  # raises the error naming a lost cell


def identifier(stem: str) -> str:
    """An organism name made from a file name."""
    name = re.sub(r"[^A-Za-z0-9_]+", "_", stem).strip("_") or "shape"
    if name[0].isdigit():
        name = "shape_" + name
    return name + "_shape" if name in KEYWORDS else name


def import_bitmap(
    text: str,
    path: str | Path,
    name: str | None = None,
    arrange: Callable[[list[TreeNode]], TreeNode] | None = None,
) -> str:
    """Organism source (canonical form) for a bitmap drawing. ``arrange`` picks a tree from
    the candidates (the breadth-first tree, then ``ray_tree``) and may re-order its siblings
    (``shapec import`` passes the compiler's formable order); it returns the first candidate
    itself when it finds nothing formable."""
    cells, seed = read_bitmap(text, path)
    if seed is None:
        seed = central_cell(cells)
    root = spanning_tree(cells, seed, path, text)
    arranged = root if arrange is None else arrange([root, ray_tree(cells, seed, path, text)])
    reordered, root = arranged is not root, arranged
    where = cells[seed]
    file = file_from_tree(
        name or identifier(Path(path).stem),
        root,
        f"{len(cells)} modules drawn in {Path(path).name}",
    )
    head = (
        f"# Imported from {Path(path).name} by `shapec import`: {len(cells)} modules, a\n"
        f"# breadth-first tree from the seed, the cell at line {where.line}, column"
        f" {where.column}.\n"
    )
    if reordered:
        head += "# Siblings are in an order in which every module stays reachable.\n"
    return head + format_ast(file)
