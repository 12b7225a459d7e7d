"""Every text input reads the same way: a UTF-8 BOM is dropped, an undecodable byte is
reported at its real line and column, a file over the size limit is refused unread."""

from __future__ import annotations

import re
from pathlib import Path

import pytest
from bounded import run_bounded

from shapec.compiler.load import compile_file
from shapec.dsl.bitmap import import_bitmap
from shapec.dsl.parser import read_source
from shapec.errors import SourceError
from shapec.experiments.spec_file import load_spec
from shapec.maps import parse_scen, read_map, read_scen
from shapec.textfile import BOM, read_text

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"
DATA = Path(__file__).parent / "data"


def _bom(path: Path, text: str) -> Path:
    path.write_bytes(BOM.encode("utf-8") + text.encode("utf-8"))
    return path


def test_a_bom_is_dropped_in_sources_maps_scens_bitmaps_and_specs(tmp_path: Path) -> None:
    cross = (EXAMPLES / "cross.org").read_text()
    assert compile_file(_bom(tmp_path / "c.org", cross)) == compile_file(EXAMPLES / "cross.org")
    grid = read_map(_bom(tmp_path / "m.map", (DATA / "astar-8x6.map").read_text()))
    assert grid.blocked.tolist() == read_map(DATA / "astar-8x6.map").blocked.tolist()
    scen = read_scen(_bom(tmp_path / "s.scen", (DATA / "astar-8x6.scen").read_text()))
    assert scen == read_scen(DATA / "astar-8x6.scen")
    bitmap = read_source(_bom(tmp_path / "b.txt", "##\n#.\n"))
    assert bitmap == "##\n#.\n" and "organism" in import_bitmap(bitmap, tmp_path / "b.txt", "b")
    (tmp_path / "a.org").write_text(cross)
    toml = 'name = "x"\norganisms = ["a.org"]\n[[algorithms]]\nname = "dam"\n'
    spec = load_spec(_bom(tmp_path / "s.toml", toml))
    assert spec.name == "x"


@pytest.mark.parametrize(
    ("data", "where"),
    [
        (b"organism a\nseed {\n  F: \xff module }\n", (3, 6)),
        (b"organism a\nseed { F: module } # \xc3\xa9t\xc3\xa9 \xe9\n", (2, 26)),
        (BOM.encode() + b"\xffx", (1, 1)),
    ],
)
def test_a_bad_byte_is_reported_where_it_is(tmp_path: Path, data: bytes, where: tuple) -> None:
    path = tmp_path / "bad.org"
    path.write_bytes(data)
    with pytest.raises(SourceError, match="not UTF-8 text") as err:
        read_text(path)
    assert (err.value.span.line, err.value.span.column) == where


def test_the_cli_names_the_bad_byte_in_one_line(tmp_path: Path) -> None:
    path = tmp_path / "bad.org"
    path.write_bytes(b"organism a\nseed {\n  F: \xff module }\n")
    out = run_bounded(["compile", str(path)])
    assert out.returncode == 2 and "Traceback" not in out.stderr
    assert re.match(rf"{re.escape(str(path))}:3:6: error: not UTF-8 text", out.first_line)


@pytest.mark.parametrize("length", ["nan", "inf", "-1", "-inf"])
def test_a_scen_length_that_is_not_a_finite_length_is_refused(length: str) -> None:
    with pytest.raises(SourceError, match="optimal length") as err:
        parse_scen(f"version 1\n0\tm\t8\t6\t0\t0\t1\t1\t1.5\n0\tm\t8\t6\t0\t0\t1\t1\t{length}\n")
    assert err.value.span.line == 3
