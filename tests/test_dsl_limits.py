"""The DSL's limits: each huge or hostile source gets a one-line ``FILE:LINE:COL: error:`` in
bounded time and memory (measured on a child process), never a traceback."""

from __future__ import annotations

import re
from pathlib import Path

import pytest
from bounded import run_bounded

from shapec.compiler.load import compile_text
from shapec.dsl.limits import MAX_NUMBER, MAX_PIECES, MAX_SOURCE_BYTES
from shapec.errors import SourceError

SECONDS, BYTES = 10.0, 1 << 30
H = "organism big\n"


def _refused(path: Path, line: int, col: int, words: str) -> None:
    out = run_bounded(["compile", str(path)], timeout=6 * SECONDS)
    assert out.returncode == 2, out.stderr
    assert "Traceback" not in out.stderr
    assert re.match(rf"{re.escape(str(path))}:{line}:{col}: error: .*{words}", out.first_line), (
        out.first_line
    )
    assert out.cpu_seconds < SECONDS and out.peak_bytes < BYTES, (out.cpu_seconds, out.peak_bytes)


def _fill(path: Path, head: str, unit: str, size: int, tail: str = "") -> Path:
    with path.open("w", encoding="utf-8") as fh:
        fh.write(head)
        fh.write(unit * ((size - len(head) - len(tail)) // len(unit)))
        fh.write(tail)
    return path


def test_a_long_sum_compiles_without_recursion() -> None:
    org = compile_text(H + "seed { F: chain " + "+".join(["1"] * 3000) + " }\n")
    assert len(org.modules) == 3001


def test_a_long_product_is_too_large(tmp_path: Path) -> None:
    src = tmp_path / "mul.org"
    src.write_text(H + "seed { F: chain " + "*".join(["999"] * 5000) + " }\n")
    _refused(src, 2, 17, "value too large")


def test_a_long_difference_nested_in_parentheses() -> None:
    expr = "(" * 3000 + "5" + "-1)" * 3000
    with pytest.raises(SourceError, match="at least 1 module"):
        compile_text(H + f"seed {{ F: chain {expr} }}\n")


def test_a_number_with_more_digits_than_any_cap(tmp_path: Path) -> None:
    src = tmp_path / "digits.org"
    src.write_text(H + "seed { F: chain " + "9" * 4301 + " }\n")
    _refused(src, 2, 17, "number too large")
    with pytest.raises(SourceError, match="number too large"):
        compile_text(H + f"seed {{ F: chain {MAX_NUMBER + 1} }}\n")
    assert len(compile_text(H + "seed { F: chain 000000000000000000003 }\n").modules) == 4


def test_a_source_above_the_size_limit_is_refused_before_reading(tmp_path: Path) -> None:
    src = _fill(tmp_path / "huge.org", H + "seed {\n", "F: module ", MAX_SOURCE_BYTES + 100)
    _refused(src, 1, 1, "too large")


def test_repeated_sides_fail_at_the_second_entry(tmp_path: Path) -> None:
    src = _fill(tmp_path / "sides.org", H + "seed {\n", "F: module ", MAX_SOURCE_BYTES - 10, "}\n")
    _refused(src, 3, 11, "side F is used twice")


def test_too_many_pieces_fail_at_the_first_one_over(tmp_path: Path) -> None:
    path = tmp_path / "pieces.org"
    with path.open("w") as fh:
        fh.write(H)
        for i in range(MAX_PIECES + 50_000):
            fh.write(f"piece p{i} = module\n")
        fh.write("seed { F: p1 }\n")
    _refused(path, MAX_PIECES + 2, 7, "more than 10,000 pieces")


def test_deep_nesting_over_the_module_cap_fails_while_reading(tmp_path: Path) -> None:
    n = 101_000
    src = tmp_path / "deep.org"
    src.write_text(H + "seed { F: " + "module { M: " * n + "module" + " }" * n + " }\n")
    _refused(src, 2, 11 + 12 * 100_000, "more than 100,000 modules, chains and piece uses")


def test_the_module_cap_is_met_during_expansion(tmp_path: Path) -> None:
    # Each piece doubles the one before: 2**40 modules, refused as soon as the count passes.
    lines = [H, "piece p0 = module\n"]
    lines += [f"piece p{i} = module {{ L: p{i - 1} R: p{i - 1} }}\n" for i in range(1, 41)]
    src = tmp_path / "double.org"
    src.write_text("".join(lines) + "seed { F: p40 }\n")
    _refused(src, 43, 11, "more than 100,000 modules")


def test_names_are_checked_as_they_are_read() -> None:
    with pytest.raises(SourceError, match="unknown name 'k'") as err:
        compile_text(H + "piece p(n, m = n) = chain n + m\nseed { F: p(1) R: chain k }\n")
    assert (err.value.span.line, err.value.span.column) == (3, 25)
    with pytest.raises(SourceError, match="unknown name 'm' in piece 'p'"):
        compile_text(H + "piece p(n = m, m = 1) = chain n\nseed { F: p }\n")
