"""Repairs of a drawing no tree makes formable: a few cell edits (fill a one-cell gap,
remove a facing end, open a counter) after which the exact decision (``compiler.drawing``)
finds a formable tree, and the small diff pictures that show them.

The search is greedy over edits near the conflict the decision names: each round tries,
in this order, filling the empty cell between two conflicting cells, removing a
conflicting cell, then filling any empty cell and removing any drawn cell within one cell
(diagonals included) of them; it keeps the first edit that makes the drawing formable or
lets the peeling get further (fewer cells left where it stalls; else the best such edit),
and stops after ``max_edits`` rounds. Each edit answers the conflict at hand; the total is
not proven the fewest.
"""

from __future__ import annotations

from collections.abc import Callable, Collection
from dataclasses import dataclass

from shapec.compiler.drawing import Decision, decide
from shapec.lattice import DIRECTIONS, Cell, connected

#: Share of the drawing's cells a repair may change (at least ``MIN_EDITS``).
EDIT_SHARE = 0.05
MIN_EDITS = 3
ADD, REMOVE = "+", "x"
#: Greedy runs each decision of the repair may take (an undecided drawing is not repaired).
REPAIR_RUNS = 40


@dataclass(frozen=True)
class Repair:
    """The edits (cell, ``ADD`` or ``REMOVE``) in the order found, the repaired cells and
    the decision on them (``formable`` False or None: the edits did not suffice)."""

    edits: tuple[tuple[Cell, str], ...]
    cells: frozenset[Cell]
    decision: Decision


def _edits_near(
    cells: frozenset[Cell], around: Collection[Cell], seed: Cell
) -> list[tuple[Cell, str]]:
    fills: list[Cell] = []
    removals: list[Cell] = []
    for x, y in around:
        for dy in (1, 0, -1):
            for dx in (-1, 0, 1):
                c = (x + dx, y + dy)
                if c in cells:
                    if c != seed and c not in removals:
                        removals.append(c)
                elif c not in fills and any((c[0] + a, c[1] + b) in cells for a, b in DIRECTIONS):
                    fills.append(c)
    key = lambda c: (-c[1], c[0])  # noqa: E731
    # First the cells between conflicting cells (a one-cell gap), then the conflicting
    # cells themselves (a facing end), then the rest of their neighbourhood.
    between = {
        ((a[0] + b[0]) // 2, (a[1] + b[1]) // 2)
        for a in around
        for b in around
        if abs(a[0] - b[0]) + abs(a[1] - b[1]) == 2 and (a[0] == b[0] or a[1] == b[1])
    }
    first = [(c, ADD) for c in sorted(between & set(fills), key=key)]
    first += [(c, REMOVE) for c in sorted(set(around) & set(removals), key=key)]
    rest = [(c, ADD) for c in sorted(fills, key=key)]
    rest += [(c, REMOVE) for c in sorted(removals, key=key)]
    return first + [e for e in rest if e not in first]


def repair(
    cells: Collection[Cell],
    seed: Cell,
    max_edits: int | None = None,
    judge: Callable[[frozenset[Cell], Cell], Decision] | None = None,
) -> Repair:
    """Edits that make the drawing formable from ``seed`` (``judge``: the decision, by
    default ``drawing.decide``); none if it already is."""
    judge = judge or (lambda cs, s: decide(cs, s, max_runs=REPAIR_RUNS))
    now = frozenset(cells)
    if max_edits is None:
        max_edits = max(MIN_EDITS, int(EDIT_SHARE * len(now)))
    decision = judge(now, seed)
    edits: list[tuple[Cell, str]] = []
    while decision.formable is not True and len(edits) < max_edits:
        around = decision.conflict.cells if decision.conflict else (seed,)
        best: tuple[int, frozenset[Cell], Decision, tuple[Cell, str]] | None = None
        for cell, kind in _edits_near(now, around, seed):
            new = now | {cell} if kind == ADD else now - {cell}
            if kind == REMOVE and not connected(new, next(iter(new))):
                continue
            got = judge(new, seed)
            if got.formable:
                best = (-1, new, got, (cell, kind))
                break
            if best is None or got.left < best[0]:
                best = (got.left, new, got, (cell, kind))
                if got.left < decision.left - 1:  # it gets further: take it
                    break
        if best is None:
            break
        _, now, decision, edit = best
        edits.append(edit)
    return Repair(tuple(edits), now, decision)


def diff_pictures(
    old: Collection[Cell], repair: Repair, seed: Cell, where: Callable[[Cell], tuple[int, int]]
) -> list[str]:
    """Small pictures of the bitmap around the edits (``+`` a cell filled, ``x`` a cell
    removed, ``#`` kept, ``@`` the seed, ``.`` empty), one per group of nearby edits, each
    row headed by its line in the bitmap (``where``: a cell's line and column)."""
    drawn = set(old)
    groups: list[list[Cell]] = []
    for cell, _ in repair.edits:
        for g in groups:
            if any(max(abs(cell[0] - c[0]), abs(cell[1] - c[1])) <= 6 for c in g):
                g.append(cell)
                break
        else:
            groups.append([cell])
    kind = dict(repair.edits)
    every = drawn | set(kind)
    bx0, bx1 = min(c[0] for c in every), max(c[0] for c in every)
    by0, by1 = min(c[1] for c in every), max(c[1] for c in every)
    out: list[str] = []
    for g in groups:  # a margin around the group, inside the drawing's box
        x0, x1 = max(min(c[0] for c in g) - 3, bx0), min(max(c[0] for c in g) + 3, bx1)
        y0, y1 = max(min(c[1] for c in g) - 2, by0), min(max(c[1] for c in g) + 2, by1)
        line0, col0 = where((x0, y1))
        out.append(f"  columns {col0}-{col0 + x1 - x0}:")
        for y in range(y1, y0 - 1, -1):
            row = []
            for x in range(x0, x1 + 1):
                c = (x, y)
                if c in kind:
                    row.append(kind[c])
                elif c == seed:
                    row.append("@")
                else:
                    row.append("#" if c in drawn else ".")
            line = line0 + (y1 - y)
            out.append(f"  {line if line >= 1 else '':>5} | {''.join(row)}")
    return out
