"""The bitmap importer: a drawing becomes source whose organism covers exactly its cells."""

from __future__ import annotations

from pathlib import Path

import pytest

from shapec.cli.import_ import imported_source
from shapec.compiler.load import compile_file, compile_text
from shapec.dsl.bitmap import identifier, import_bitmap
from shapec.errors import SourceError

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


def _drawn(text: str) -> set[tuple[int, int]]:
    return {
        (x, -y) for y, row in enumerate(text.splitlines()) for x, c in enumerate(row) if c in "#@"
    }


def _normalised(cells: set[tuple[int, int]]) -> set[tuple[int, int]]:
    x0, y0 = min(x for x, _ in cells), min(y for _, y in cells)
    return {(x - x0, y - y0) for x, y in cells}


@pytest.mark.parametrize(
    "drawing",
    [
        "#\n",
        "###\n",
        "..#..\n.###.\n##.##\n.###.\n..#..\n",  # a ring
        "#####\n#...#\n#.###\n#...#\n#####\n..#..\n",
        "#.#.#\n#####\n#.#.#\n",
    ],
)
def test_import_covers_the_drawing(drawing: str) -> None:
    org = compile_text(import_bitmap(drawing, "shape.txt"))
    assert _normalised(set(org.cells())) == _normalised(_drawn(drawing))
    assert len(org) == len(_drawn(drawing))


def test_seed_marker_and_bfs_depth() -> None:
    drawing = "@####\n"
    org = compile_text(import_bitmap(drawing, "line.txt"))
    assert org.cells() == [(0, 0), (1, 0), (2, 0), (3, 0), (4, 0)]
    # Without a marker the seed is central: branches are at most 2 long.
    org = compile_text(import_bitmap("#####\n", "line.txt"))
    assert max(abs(x) for x, _ in org.cells()) == 2


def test_straight_runs_become_chains() -> None:
    source = import_bitmap("#\n#\n@\n#\n#\n", "bar.txt")
    assert "F: chain 2" in source and "B: chain 2" in source


def test_disconnected_bitmap_names_the_file() -> None:
    with pytest.raises(SourceError) as info:
        import_bitmap("##..\n....\n..##\n", "two.txt")
    text = info.value.render()
    assert text.startswith("two.txt:3:3: error: the bitmap is not connected (2 separate pieces)")


def test_bad_character_and_two_seeds() -> None:
    with pytest.raises(SourceError) as info:
        import_bitmap("##x\n", "bad.txt")
    assert info.value.render().startswith("bad.txt:1:3: error: unexpected character 'x'")
    with pytest.raises(SourceError, match="second '@'"):
        import_bitmap("@#@\n", "bad.txt")
    with pytest.raises(SourceError, match="no '#' cells"):
        import_bitmap("...\n", "empty.txt")


def test_identifier() -> None:
    assert identifier("my letter-A") == "my_letter_A"
    assert identifier("3d") == "shape_3d"
    assert identifier("seed") == "seed_shape"


def test_gear_example_is_its_bitmap() -> None:
    drawing = (EXAMPLES / "gear.txt").read_text()
    org = compile_file(EXAMPLES / "gear.org")
    assert len(org) > 1000
    assert _normalised(set(org.cells())) == _normalised(_drawn(drawing))
    # As `shapec import` writes it: the peeled tree.
    assert (EXAMPLES / "gear.org").read_text() == imported_source(drawing, EXAMPLES / "gear.txt")


def test_peel_tree_covers_the_drawing_and_keeps_a_stalled_peel_apart() -> None:
    from shapec.compiler.formability import DrawingPeel
    from shapec.dsl.bitmap import peel_tree, read_bitmap

    drawing = "#####\n#...#\n#.#.#\n#####\n"  # a spur inside a ring, facing the top row
    cells, _ = read_bitmap(drawing, "spur.txt")
    tree = peel_tree(cells, (0, -3), "spur.txt", drawing, DrawingPeel(list(cells)))
    assert tree is not None
    org = compile_text(imported_source(drawing, Path("spur.txt")))
    assert _normalised(set(org.cells())) == _normalised(_drawn(drawing))

    class Never:  # a model in which nothing can leave: the peeling stalls at once
        def can_leave(self, cell: tuple[int, int], parent: tuple[int, int]) -> bool:
            return False

        def straight_out(self, cell: tuple[int, int], parent: tuple[int, int]) -> bool:
            return False

        def turns_at_approach(self, cell: tuple[int, int], parent: tuple[int, int]) -> bool:
            return False

        def remove(self, cell: tuple[int, int]) -> None:
            raise AssertionError("nothing leaves")

    assert peel_tree(cells, (0, -3), "spur.txt", drawing, Never()) is None


def test_a_two_wide_band_docks_one_row_across_from_the_other() -> None:
    # Two parallel chains would dock the top row along itself, flush with the bottom row
    # docked beside it: a lane no robot can turn in. The peeled tree prefers a parent from
    # which the approach cell can turn, so the top row docks from below, out of open space.
    org = compile_text(imported_source("########\n@#######\n", Path("band.txt")))
    cell = {m.id: m.cell for m in org.modules}
    parent = {m.cell: cell[m.parent] for m in org.modules if m.parent is not None}
    assert all(parent[(x, 1)] == (x, 0) for x in range(7))
    assert all(parent[(x, 0)] == (x - 1, 0) for x in range(1, 8))
