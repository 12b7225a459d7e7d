"""The catalogue of typical syntax mistakes, matched with lark's ``match_examples``.

Each entry is a message and a few small programs that fail in the same parser state as the
mistake it names (the way lark's own grammar loader explains errors). Order matters: for an
error lark picks an example with the exact same token, else one with the same token type,
else the first entry whose example fails in the same state.
"""

from __future__ import annotations

import contextlib
from collections.abc import Callable

from lark import Lark, Token
from lark.exceptions import UnexpectedCharacters, UnexpectedInput, UnexpectedToken

from shapec.errors import Note, SourceError, Span

H = "organism a\n"  # a valid header to put in front of the examples below

MISSING_BRACE = "missing '}': a block is not closed"
TWO_SEEDS = "two seeds: an organism has exactly one `seed { ... }` block"
UNKNOWN_TOP = "unknown keyword {got}: expected `piece` or `seed` at the top level"
#: Tokens the parser expects between top-level items.
TOP_LEVEL = frozenset({"$END", "PIECE", "SEED"})

#: (message, examples). ``{got}`` in a message becomes the offending text.
CATALOGUE: tuple[tuple[str, tuple[str, ...]], ...] = (
    (
        "a file starts with the header `organism NAME`, got {got}",
        ("seed { }", "piece p = module", "cross", "{", "organism_x a"),
    ),
    (
        "`organism` needs a name, e.g. `organism cross`, got {got}",
        ("organism { }", 'organism "a cross"', "organism 3", "organism"),
    ),
    (
        "unexpected {got} after the header: a description is one line in double quotes, "
        '`organism cross "seven modules"`, and `piece` or `seed` follow',
        ("organism a 'x'", 'organism a "x\n"', "organism a x", "organism a 3"),
    ),
    (
        "a block needs its owner: write `seed { ... }` (or `piece NAME { ... }`), got {got}",
        (H + "{ F: module }", 'organism a "d" { }', H + "piece p { } { }", H + "seed { } { }"),
    ),
    (
        TWO_SEEDS,
        (
            H + "seed { } seed { }",
            H + "seed { } piece p = module seed { }",
            H + "piece p = module seed { } seed { }",
        ),
    ),
    (
        "missing seed: the organism needs a `seed { ... }` block",
        (H, H + "piece p = module", H + "piece p { L: module }", 'organism a "d"'),
    ),
    (
        UNKNOWN_TOP,
        (
            'organism a "d" seeds { }',
            H + "piece p = module seeds",
            H + "seed { } peice",
            H + "seed { } F: module",
            H + "piece p = module x",
            H + "piece p = chain 2 x",
            H + "piece p { } x",
        ),
    ),
    (
        "unmatched '}': there is no block to close",
        (
            H + "seed { } }",
            H + "piece p = module }",
            H + "piece p = chain 2 }",
            H + "piece p { } }",
        ),
    ),
    (
        "`seed` is followed by a block of sides, e.g. `seed { F: module }`, got {got}",
        (H + "seed F: module", H + "seed", H + "seed = module", H + "seed seed"),
    ),
    (
        "`piece` needs a name, e.g. `piece leg(n) = chain n`, got {got}",
        (
            H + "piece = module",
            H + "piece { }",
            H + "piece (n) = chain n",
            H + "piece",
        ),
    ),
    (
        "a piece is defined as `piece NAME = node` or `piece NAME { sides }`, got {got}",
        (
            H + "piece p module",
            H + "piece p(n) chain n",
            H + "piece p: module",
            H + "piece p",
            H + "piece p(n)",
        ),
    ),
    (
        "a parameter is a name, optionally with a default: `piece leg(n, toes = 2)`, got {got}",
        (
            H + "piece p(3) = module",
            H + "piece p(n,) = module",
            H + "piece p(n m) = module",
            H + "piece p(n",
        ),
    ),
    (
        "missing ':' after the side name, e.g. `F: module`, got {got}",
        (
            H + "seed { F module }",
            H + "seed { F chain 2 }",
            H + "seed { F { } }",
            H + "seed { F }",
            H + "seed { F = module }",
            H + "seed { F 3 }",
            H + "seed { F L: module }",
            H + 'seed { F "x" }',
            H + "seed { F",
        ),
    ),
    (
        MISSING_BRACE,
        (
            H + "seed {",
            H + "seed { F: module",
            H + "seed { F: module { L: module }",
            H + "seed { F: chain 2",
            H + "seed { F: leg(2)",
            H + "seed { F: leg",
            H + "seed { F: module piece",
            H + "seed { F: module seed",
            H + "piece p = module { L: module",
        ),
    ),
    (
        "a side is a name like F, R, B, L (the seed) or L, M, R, then ':', got {got}",
        (H + "seed { 3: module }", H + "seed { : module }", H + "seed { { } }"),
    ),
    (
        "bad number {got}: numbers are whole and not negative, e.g. `chain 3` or `leg(n + 1)`",
        (
            H + "seed { F: chain 2.5 }",
            H + "seed { F: chain -1 }",
            H + "seed { F: chain 3x }",
            H + "seed { F: leg(2.5) }",
            H + "seed { F: leg(-1) }",
            H + "seed { F: chain 2 + 1.5 }",
            H + "seed { F: chain 2 * -1 }",
            H + "seed { F: chain (2.5) }",
            H + "piece p(n = 2.5) = module",
        ),
    ),
    (
        "`chain` needs a length, e.g. `chain 3`, got {got}",
        (H + "seed { F: chain }", H + "seed { F: chain { } }", H + "seed { F: chain"),
    ),
    (
        "a side is followed by `module`, `chain N` or a piece name, got {got}",
        (
            H + "seed { F: }",
            H + "seed { F: 3 }",
            H + "seed { F: { } }",
            H + "seed { F:",
        ),
    ),
    (
        "missing module after a side: write e.g. `F: module` before the next side, got {got}",
        (H + "seed { F: R: module }", H + "seed { F: module { L: R: module } }"),
    ),
    (
        "unexpected {got} after a piece name (did you mean `chain N`?)",
        (H + "seed { F: chian 3 }", H + "seed { F: leg 3 }"),
    ),
    (
        "a piece use takes its arguments in parentheses, e.g. `leg(3)`, got {got}",
        (H + "seed { F: leg { } }", H + "seed { F: leg(2) { } }"),
    ),
    (
        "missing ')' after the arguments, got {got}",
        (
            H + "seed { F: leg(2 }",
            H + "seed { F: leg(2 3) }",
            H + "seed { F: leg(2,) }",
            H + "seed { F: leg(2",
            H + "seed { F: chain (2 }",
        ),
    ),
    (
        "an expression is a number, a parameter, `+`, `-`, `*` or parentheses, got {got}",
        (
            H + "seed { F: chain 2 + }",
            H + "seed { F: chain 2 * }",
            H + "seed { F: leg(2 + ) }",
            H + "seed { F: chain ( }",
            H + "piece p(n = ) = module",
        ),
    ),
)


def _describe(exc: UnexpectedInput, text: str) -> str:
    if isinstance(exc, UnexpectedToken):
        tok: Token = exc.token
        if tok.type == "$END":
            return "the end of the file"
        return repr(str(tok))
    if isinstance(exc, UnexpectedCharacters):
        pos = exc.pos_in_stream or 0
        end = pos
        while end < len(text) and not text[end].isspace() and end - pos < 12:
            end += 1
        return repr(text[pos : max(end, pos + 1)])
    return "this"


def _end_of_text(text: str) -> Span:
    """The place just after the last non-blank character (where a missing '}' belongs)."""
    lines = text.rstrip().splitlines() or [""]
    return Span(len(lines), len(lines[-1]) + 1)


def _error_span(exc: UnexpectedInput, text: str) -> Span:
    if isinstance(exc, UnexpectedToken) and exc.token.type == "$END":
        return _end_of_text(text)
    if isinstance(exc, UnexpectedToken):
        tok = exc.token
        return Span(tok.line or 1, tok.column or 1, tok.end_line, tok.end_column)
    return Span(exc.line or 1, exc.column or 1)


def _tokens(text: str, parser: Lark) -> list[Token]:
    """The tokens of a text, as far as it can be lexed (an error here is not our concern)."""
    out: list[Token] = []
    with contextlib.suppress(UnexpectedInput):
        out.extend(parser.lex(text))
    return out


def _tok_span(tok: Token) -> Span:
    return Span(tok.line or 1, tok.column or 1, tok.end_line, tok.end_column)


def unclosed_braces(text: str, parser: Lark) -> list[Span]:
    """The '{' of every block not closed by the end of the text, outermost first."""
    stack: list[Span] = []
    for tok in _tokens(text, parser):
        if tok.type == "LBRACE":
            stack.append(_tok_span(tok))
        elif tok.type == "RBRACE" and stack:
            stack.pop()
    return stack


def _first_seed(text: str, before: Span, parser: Lark) -> Span | None:
    """Where the first `seed` keyword is, for the note of a 'two seeds' error."""
    for tok in _tokens(text, parser):
        if tok.type == "SEED" and (tok.line, tok.column) != (before.line, before.column):
            return _tok_span(tok)
    return None


class _TopState(int):
    """A parser state compared by its LALR state only, not the depth of the stack.

    lark compares whole parser states, so an example would only match an error at the same
    nesting depth; comparing the top state lets one example stand for every depth. (An int,
    because lark's debug logging formats states with %d.)
    """

    def __eq__(self, other: object) -> bool:
        return int(self) == getattr(other, "position", other)

    def __hash__(self) -> int:
        return int.__hash__(self)


def match_message(exc: UnexpectedInput, parse_fn: Callable[[str], object]) -> str | None:
    """The catalogue message for an error, or None when no example fails the same way."""
    state = getattr(exc, "state", None)
    if state is not None and hasattr(state, "position"):
        exc.state = _TopState(state.position)
    return exc.match_examples(
        parse_fn,
        [(msg, list(examples)) for msg, examples in CATALOGUE],
        token_type_match_fallback=True,
        use_accepts=True,
    )


def syntax_error(exc: UnexpectedInput, text: str, parser: Lark) -> SourceError:
    """The ``SourceError`` for one lark exception of ``parser``: a catalogue message, its place.

    The parser is passed in (not imported) so that this module sits below ``dsl.parser``.
    """
    message = match_message(exc, parser.parse)
    got = _describe(exc, text)
    span = _error_span(exc, text)
    notes: list[Note] = []
    expected = sorted(getattr(exc, "expected", None) or getattr(exc, "allowed", None) or ())
    if message is None and expected and set(expected) <= TOP_LEVEL:
        message = UNKNOWN_TOP  # between top-level items, in a state no example reaches
    if message is None:
        message = f"unexpected {got}"
        if expected:
            message += f" (expected {', '.join(expected)})"
    elif message == MISSING_BRACE:
        notes = [Note(s, "this '{' is never closed") for s in unclosed_braces(text, parser)[-1:]]
    elif message == TWO_SEEDS:
        first = _first_seed(text, span, parser)
        notes = [Note(first, "the first seed")] if first else []
    return SourceError(message.replace("{got}", got), span, notes=notes)
