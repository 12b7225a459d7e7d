"""MovingAI map and scenario reading: the cells, the coordinate convention, the errors."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from scipy import ndimage

from shapec.errors import ShapecError, SourceError
from shapec.maps import (
    GridMap,
    check_scen_fits,
    map_text,
    parse_map,
    parse_scen,
    random_map,
    read_map,
    read_scen,
    scen_text,
)

DATA = Path(__file__).parent / "data"


def test_read_map_blocked_chars_and_orientation() -> None:
    g = read_map(DATA / "astar-8x6.map")
    assert (g.width, g.height) == (8, 6)
    # blocked[y, x] with y = row from the top: '@' at row 1, columns 2 and 3.
    assert g.blocked[1, 2] and g.blocked[1, 3] and g.blocked[2, 2]
    assert g.blocked[2, 6]  # 'T'
    assert g.blocked[4, 1] and g.blocked[4, 6]  # 'O' and 'W'
    assert int(g.blocked.sum()) == 7
    assert g.free((0, 0)) and not g.free((2, 1)) and not g.free((8, 0)) and not g.free((0, -1))
    assert sorted(map(tuple, g.obstacle_cells().tolist()))[:2] == [(1, 4), (2, 1)]


def test_map_text_round_trip() -> None:
    g = read_map(DATA / "astar-8x6.map")
    again = parse_map(map_text(g))
    assert np.array_equal(again.blocked, g.blocked)


@pytest.mark.parametrize(
    ("text", "where", "what"),
    [
        ("type octile\nheight 2\nwidth 3\nmap\n...\n.x.\n", ":6:2:", "unknown map character"),
        ("type octile\nheight 2\nwidth 3\nmap\n...\n..\n", ":6:3:", "row 1 has 2 cells"),
        ("type octile\nheight 3\nwidth 3\nmap\n...\n...\n", ":7:", "header says 3 rows"),
        ("type octile\nheight two\nwidth 3\nmap\n", ":2:1:", "'height N'"),
        ("height 2\n", ":1:1:", "type octile"),
        ("type octile\nheight 1\nwidth 1\nmop\n.\n", ":4:", "'map'"),
    ],
)
def test_bad_maps_name_file_line_col(text: str, where: str, what: str) -> None:
    with pytest.raises(SourceError) as exc:
        parse_map(text, "bad.map")
    msg = exc.value.render()
    assert msg.startswith("bad.map" + where), msg
    assert what in msg


def test_read_scen_fields() -> None:
    entries = read_scen(DATA / "astar-8x6.scen")
    assert len(entries) == 5
    e = entries[0]
    assert (e.start, e.goal, e.map_width, e.map_height) == ((0, 0), (7, 5), 8, 6)
    assert parse_scen(scen_text(entries)) == entries


def test_bad_scen_lines() -> None:
    with pytest.raises(SourceError) as exc:
        parse_scen("version 1\n0\tm.map\t8\t6\t0\t0\t7\n", "s.scen")
    assert exc.value.render().startswith("s.scen:2:1: error: expected 9 fields")
    with pytest.raises(SourceError, match="not a number"):
        parse_scen("version 1\n0\tm.map\t8\t6\ta\t0\t7\t5\t1.0\n", "s.scen")
    with pytest.raises(SourceError, match="no entries"):
        parse_scen("version 1\n", "s.scen")


def test_scen_cells_checked_against_the_map() -> None:
    g = read_map(DATA / "astar-8x6.map")
    entries = parse_scen("version 1\n0\tm\t8\t6\t2\t1\t0\t0\t1\n")
    with pytest.raises(ShapecError, match=r"s.scen:2: error: start \(2, 1\) is on an obstacle"):
        check_scen_fits(entries, g, "s.scen")
    # The line named is the file's own, without a version line and after blank lines too.
    entries = parse_scen("0\tm\t8\t6\t0\t0\t0\t0\t1\n\n0\tm\t8\t6\t9\t1\t0\t0\t1\n")
    with pytest.raises(ShapecError, match=r"s.scen:3: error: start \(9, 1\) is off the 8x6 map"):
        check_scen_fits(entries, g, "s.scen")


def test_missing_file_is_a_clean_error(tmp_path: Path) -> None:
    with pytest.raises(ShapecError, match="no such file"):
        read_map(tmp_path / "nope.map")
    with pytest.raises(ShapecError, match=r":1:1: error: cannot read the file: is a directory$"):
        read_map(tmp_path)
    (tmp_path / "bin.scen").write_bytes(b"version 1\n\xd0\xff\n")
    with pytest.raises(ShapecError, match=r"bin.scen:2:1: error: not UTF-8 text"):
        read_scen(tmp_path / "bin.scen")


def test_random_map_is_seeded_and_connected() -> None:
    a = random_map(16, 12, 0.1, np.random.default_rng(4))
    b = random_map(16, 12, 0.1, np.random.default_rng(4))
    assert np.array_equal(a.blocked, b.blocked)
    assert int(a.blocked.sum()) == round(0.1 * 16 * 12)
    _, parts = ndimage.label(~a.blocked)
    assert parts == 1
    assert GridMap.empty(3, 2).centre() == (1, 1)
