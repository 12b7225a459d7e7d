"""The seed's closure decision for a vacancy the organism closes in after it was decided."""

from __future__ import annotations

from shapec.formers.dam.closure import decide
from shapec.formers.dam.subtrees import Node
from shapec.lattice import Cell

# A ring 5 wide and 7 high, grown from the seed in the middle of its bottom row (headings:
# the direction a module faces its parent, 0 +y, 1 +x, 2 -y, 3 -x). The lost module sits on
# the seed's inner side: it docks from the ring's inside, down the middle column.
_CELLS: list[tuple[Cell, int, Cell | None]] = [
    ((2, 0), 0, None),
    ((2, 1), 2, (2, 0)),  # the lost module
    ((1, 0), 1, (2, 0)), ((0, 0), 1, (1, 0)), ((3, 0), 3, (2, 0)), ((4, 0), 3, (3, 0)),
    *(((0, y), 2, (0, y - 1)) for y in range(1, 7)),
    *(((4, y), 2, (4, y - 1)) for y in range(1, 6)),
    ((1, 6), 3, (0, 6)), ((2, 6), 3, (1, 6)), ((3, 6), 3, (2, 6)),
]


def _tree() -> tuple[dict[int, Node], dict[Cell, int]]:
    ids = {cell: i for i, (cell, _, _) in enumerate(_CELLS)}
    tree = {ids[c]: Node(c, h, None if p is None else ids[p]) for c, h, p in _CELLS}
    return tree, ids


def test_a_vacancy_the_ring_closes_later_is_decided_again_when_it_is():
    """Decided open while the ring's arms are short, the way in leads out past the arms'
    final height: the ring's top row docks on it, so the seed looks again when the ring
    closes and names a blocking part (here the right arm's top, smallest subtree first)."""
    tree, ids = _tree()
    early = {(x, 0) for x in range(5)} | {(0, 1), (0, 2), (4, 1), (4, 2)}
    cells = {c: ids[c] for c in early}
    decision = decide(tree, cells, [1], 0)
    assert decision.feasible and not decision.roots
    later = [c for c, _, _ in _CELLS if c not in early and c != (2, 1)]
    for cell in later:  # growth goes on; the seed looks again where a docking is watched
        cells[cell] = ids[cell]
        if cell in decision.watch:
            decision = decide(tree, cells, [1], 0)
            if decision.roots:
                break
    assert cell == (2, 6)  # decided again on the docking that closed the way
    assert decision.feasible and decision.roots == (ids[(4, 4)],)
    assert decision.removed == (ids[(4, 4)], ids[(4, 5)])
