"""Syntax errors: the whole catalogue, positions, carets, and sources lark must cope with."""

from __future__ import annotations

import pytest
from lark.exceptions import UnexpectedInput

from shapec.compiler.load import compile_text
from shapec.dsl.parser import parse_raw, parse_text
from shapec.dsl.syntax_errors import CATALOGUE, match_message
from shapec.errors import SourceError


def test_every_catalogue_example_is_named_by_its_own_entry() -> None:
    for message, examples in CATALOGUE:
        for example in examples:
            with pytest.raises(UnexpectedInput) as info:
                parse_raw(example)
            assert match_message(info.value, parse_raw) == message, example


def _error(text: str) -> SourceError:
    with pytest.raises(SourceError) as info:
        parse_text(text, "t.org")
    return info.value


@pytest.mark.parametrize(
    ("text", "where", "words"),
    [
        ("organism a\nseed {\n  F module\n}\n", (3, 5), "missing ':'"),
        ("organism a\nseed {\n  F: module\n", (3, 12), "missing '}'"),
        ("organism a\n", (1, 11), "missing seed"),
        ("organism a\nseed { }\nseed { }\n", (3, 1), "two seeds"),
        ("organism a\nseed { F: chain 2.5 }\n", (2, 17), "bad number"),
        ("organism a\nseed { F: chain -1 }\n", (2, 17), "bad number"),
        ("organism a\nseeds { }\n", (2, 1), "unexpected 'seeds'"),
        ("organism a\nseed { }\npeice p = module\n", (3, 1), "unknown keyword 'peice'"),
        ("seed { }\n", (1, 1), "organism NAME"),
        ("organism a\nseed { F: chain }\n", (2, 17), "`chain` needs a length"),
        ("organism a\nseed { F: }\n", (2, 11), "a side is followed by"),
        ("organism a\nseed { F: leg(2 }\n", (2, 17), "missing ')'"),
        ("organism a\nseed { } }\n", (2, 10), "unmatched '}'"),
    ],
)
def test_named_errors_at_their_place(text: str, where: tuple[int, int], words: str) -> None:
    err = _error(text)
    assert (err.span.line, err.span.column) == where
    assert words in err.message
    assert err.render().startswith(f"t.org:{where[0]}:{where[1]}: error: ")


def test_missing_brace_points_at_the_unclosed_one() -> None:
    err = _error("organism a\nseed {\n  F: module {\n    L: module\n}\n")
    assert [(n.span.line, n.span.column) for n in err.notes] == [(2, 6)]


def test_two_seeds_points_at_the_first() -> None:
    err = _error("organism a\nseed { }\n\nseed { F: module }\n")
    assert [(n.span.line, n.span.column) for n in err.notes] == [(2, 1)]


def test_render_has_source_line_and_caret() -> None:
    lines = _error("organism a\nseed { F module }\n").render().splitlines()
    assert lines[1].strip() == "seed { F module }"
    assert lines[2].index("^") - lines[1].index("s") == len("seed { F ")


def test_keywords_need_a_word_boundary() -> None:
    # `modules` is a piece name, not `module` followed by `s`.
    text = "organism a\npiece modules = chain 2\nseed { F: modules }\n"
    assert len(compile_text(text)) == 3


def test_free_layout_comments_and_separators() -> None:
    text = "organism   a  # name\n  seed{F:module;R:chain 2,L: module{M:module}}# end"
    assert len(compile_text(text)) == 6


def test_deeply_nested_source_parses() -> None:
    depth = 3000  # far beyond Python's recursion limit: every pass must be iterative
    text = "organism deep\nseed { F: " + "module { L: module M: " * depth + "module"
    text += " }" * depth + " }\n"
    org = compile_text(text)
    assert len(org) == 1 + 2 * depth + 1


def test_a_stray_name_between_top_level_items_is_an_unknown_keyword() -> None:
    # After a piece whose body ends in a block, no catalogue example reaches the state.
    from shapec.compiler.load import compile_text

    for text, col in (
        ("organism a\npiece t(n) = chain 2 { L: chain n }\nece frond", 1),
        ("organism a\npiece leg(n = 3) = chain n { L: module }\n    L: leg\nseed { }", 5),
    ):
        with pytest.raises(
            SourceError, match=r"unknown keyword .*: expected `piece` or `seed`"
        ) as e:
            compile_text(text)
        assert (e.value.span.line, e.value.span.column) == (3, col)
