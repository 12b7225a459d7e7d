"""Semantic errors with their places: overlaps (both modules), sides, pieces, size cap."""

from __future__ import annotations

import pytest

from shapec.compiler import ir
from shapec.compiler.load import compile_text
from shapec.dsl import expand
from shapec.errors import SourceError
from shapec.lattice import MAX_MODULES


def _error(text: str) -> SourceError:
    with pytest.raises(SourceError) as info:
        compile_text(text, "t.org")
    return info.value


def _at(err: SourceError) -> tuple[int, int]:
    return err.span.line, err.span.column


def _notes(err: SourceError) -> list[tuple[int, int]]:
    return [(n.span.line, n.span.column) for n in err.notes]


def test_overlap_points_at_both_modules() -> None:
    text = "organism a\nseed {\n  F: module { R: module }\n  L: module { L: module }\n}\n"
    # F's R is west of (0, 1): (-1, 1). L's module (-1, 0) faces east, its L is north: (-1, 1).
    err = _error(text)
    assert "two modules in lattice cell (-1, 1)" in err.message
    assert _at(err) == (4, 18)
    assert _notes(err) == [(3, 18)]
    assert "the other module" in err.notes[0].message


def test_overlap_inside_a_piece_points_at_use_and_body() -> None:
    text = (
        "organism a\n"
        "piece leg(n) = chain n { L: module, R: module }\n"
        "seed {\n"
        "  R: leg(3)\n"
        "  F: chain 1 { L: leg(1) }\n"
        "}\n"
    )
    # F's module (0,1) faces south; its L is east: (1,1); leg(1) there faces west and its R is
    # north (1,2), its L south (1,0): taken by the first leg's first module.
    err = _error(text)
    assert "(1, 0)" in err.message and "piece 'leg'" in err.message
    assert _at(err) == (5, 19)  # the use site in the seed tree
    lines = _notes(err)
    assert lines[0] == (2, 29)  # ... made by `L: module` in the piece body
    assert (4, 6) in lines  # the other module: the first leg, used on line 4
    assert "module 1 of this chain of 3" in err.render()


def test_side_used_twice() -> None:
    err = _error("organism a\nseed {\n  F: module\n  R: module\n  F: chain 2\n}\n")
    assert "side F is used twice" in err.message
    assert _at(err) == (5, 3)
    assert _notes(err) == [(3, 3)]


def test_side_not_on_a_non_seed_module() -> None:
    err = _error("organism a\nseed { F: module { F: module } }\n")
    assert "side 'F' does not exist on a non-seed module" in err.message
    assert _at(err) == (2, 20)


def test_m_is_not_a_seed_side() -> None:
    err = _error("organism a\nseed { M: module }\n")
    assert "does not exist on the seed" in err.message and _at(err) == (2, 8)


def test_side_inside_a_piece_body() -> None:
    err = _error("organism a\npiece p = module { B: module }\nseed { F: p }\n")
    assert _at(err) == (2, 20)


def test_undefined_piece_with_suggestion() -> None:
    err = _error("organism a\npiece leg = chain 2\nseed {\n  F: lgs\n}\n")
    assert "undefined piece 'lgs'" in err.message and "'leg'" in err.message
    assert _at(err) == (4, 6)


def test_cyclic_pieces() -> None:
    text = "organism a\npiece a = module { L: b }\npiece b = chain 2 { M: a }\nseed { F: a }\n"
    err = _error(text)
    assert "uses itself: a -> b -> a" in err.message
    assert _at(err) == (3, 24)


def test_piece_using_itself_directly() -> None:
    err = _error("organism a\npiece a = module { L: a }\nseed { F: a }\n")
    assert "piece 'a' uses itself: a -> a" in err.message


def test_piece_defined_twice() -> None:
    err = _error("organism a\npiece p = module\npiece p = chain 2\nseed { }\n")
    assert _at(err) == (3, 7) and _notes(err) == [(2, 7)]


def test_wrong_number_of_arguments() -> None:
    err = _error("organism a\npiece p(n, m = 2) = chain n + m\nseed { F: p(1, 2, 3) }\n")
    assert "takes 1 to 2 arguments" in err.message and _at(err) == (3, 11)


def test_unknown_parameter_name() -> None:
    err = _error("organism a\npiece p(n) = chain m\nseed { F: p(1) }\n")
    assert "unknown name 'm' in piece 'p'" in err.message and _at(err) == (2, 20)


def test_chain_of_zero_from_an_argument() -> None:
    err = _error("organism a\npiece p(n) = chain n - 1\nseed {\n  F: p(1)\n}\n")
    assert "at least 1 module, got a length of 0" in err.message
    assert _at(err) == (4, 6)  # the use that passed 1
    assert _notes(err) == [(2, 20)]  # the expression in the piece


def test_size_cap() -> None:
    err = _error(f"organism a\nseed {{ F: chain {MAX_MODULES} }}\n")
    assert "size cap" in err.message and _at(err) == (2, 11)


def test_size_cap_through_pieces_stops_early(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(expand, "MAX_MODULES", 5_000)  # same code path, less work
    # 4^12 modules if expanded: the expander must stop at the cap, not build them.
    lines = ["organism a", "piece p0 = module"]
    for k in range(1, 13):
        lines.append(f"piece p{k} = module {{ L: p{k - 1} M: p{k - 1} R: p{k - 1} }}")
    lines.append("seed { F: p12 R: p12 B: p12 L: p12 }")
    err = _error("\n".join(lines) + "\n")
    assert "size cap" in err.message


def test_cap_is_inclusive(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(expand, "MAX_MODULES", 2_000)
    monkeypatch.setattr(ir, "MAX_MODULES", 2_000)
    assert len(compile_text("organism a\nseed { F: chain 1999 }\n")) == 2_000
    with pytest.raises(SourceError, match="size cap"):
        compile_text("organism a\nseed { F: chain 2000 }\n")


def test_errors_carry_the_file_and_text() -> None:
    err = _error("organism a\nseed { F: nope }\n")
    assert err.render().splitlines()[0].startswith("t.org:2:11: error: undefined piece")
    assert "^~~~" in err.render()
