"""compile_file / compile_text on the thesis' five shapes: cells, headings, recruitment order."""

from __future__ import annotations

from pathlib import Path

import pytest

from shapec.compiler import dam
from shapec.compiler.load import compile_file, compile_text
from shapec.errors import SourceError

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"

# (cells by id, sequence) worked out by hand from the lattice conventions (shapec.lattice).
THESIS = {
    "cross": (
        [(0, 0), (0, 1), (1, 0), (0, -1), (-1, 0), (2, 0), (0, -2)],
        "F 0 R B 0 0 B B 0 0 L 0",
    ),
    "snake": ([(0, 0), (1, 0), (2, 0), (3, 0), (4, 0), (5, 0)], "R B B B B 0 0 0 0 0"),
    "tshape": ([(0, 0), (-1, 0), (1, 0), (0, -1), (0, -2), (0, -3)], "L 0 R 0 B B B 0 0 0"),
    "hshape": (
        [(0, 0), (0, 1), (0, -1), (1, 0), (2, 0), (2, 1), (2, -1)],
        "F 0 B 0 R B R 0 L 0 0 0",
    ),
    "ishape": (
        [(0, 0), (-1, 0), (1, 0), (0, -1), (0, -2), (-1, -2), (1, -2)],
        "L 0 R 0 B B L 0 R 0 0 0",
    ),
}


@pytest.mark.parametrize("name", sorted(THESIS))
def test_thesis_shapes(name: str) -> None:
    org = compile_file(EXAMPLES / f"{name}.org")
    cells, seq = THESIS[name]
    assert org.name == name
    assert org.cells() == cells
    assert " ".join(dam.sequence(org)) == seq
    assert org.description


def test_ishape_is_hshape_turned_90_degrees() -> None:
    h = compile_file(EXAMPLES / "hshape.org").cells()
    i = compile_file(EXAMPLES / "ishape.org").cells()
    turned = {(y, -x) for x, y in h}  # clockwise
    dx = min(x for x, _ in i) - min(x for x, _ in turned)
    dy = max(y for _, y in i) - max(y for _, y in turned)
    assert {(x + dx, y + dy) for x, y in turned} == set(i)


def test_headings_face_the_parent() -> None:
    org = compile_file(EXAMPLES / "cross.org")
    for m in org.modules[1:]:
        parent = org.modules[m.parent]
        fx, fy = [(0, 1), (1, 0), (0, -1), (-1, 0)][m.heading]
        assert (m.cell[0] + fx, m.cell[1] + fy) == parent.cell


def test_written_order_is_recruitment_order() -> None:
    middle_out = compile_text("organism a seed { L: module R: module F: module }")
    left_first = compile_text("organism a seed { R: module L: module F: module }")
    assert [m.side for m in middle_out.modules[1:]] == ["L", "R", "F"]
    assert [m.side for m in left_first.modules[1:]] == ["R", "L", "F"]


def test_missing_file_is_a_source_error(tmp_path: Path) -> None:
    with pytest.raises(SourceError) as info:
        compile_file(tmp_path / "nope.org")
    assert "nope.org" in info.value.render()
