"""Text -> AST: the cached LALR parser, the Transformer to frozen dataclasses, syntax errors.

The grammar is loaded once per process. Syntax errors are named from the catalogue in
``shapec.dsl.syntax_errors`` and raised as ``SourceError`` with the file, line and column.
"""

from __future__ import annotations

import functools
import importlib.resources
import re
import threading
from dataclasses import dataclass, field
from pathlib import Path

from lark import Lark, Token, Transformer
from lark.exceptions import UnexpectedInput

from shapec.dsl import ast
from shapec.dsl.check import check_side, defined_twice, unknown_name_message
from shapec.dsl.limits import MAX_NODES, MAX_NUMBER, MAX_PIECES, MAX_SOURCE_BYTES, MAX_TERMS
from shapec.dsl.syntax_errors import syntax_error
from shapec.errors import SourceError, Span
from shapec.textfile import read_text

GRAMMAR_NAME = "organism.lark"


def grammar_path() -> Path:
    """The grammar file: inside the installed package, else the repository's ``grammars/``."""
    packaged = importlib.resources.files("shapec") / "grammars" / GRAMMAR_NAME
    if packaged.is_file():
        return Path(str(packaged))
    # Editable install: the wheel's force-include has not run; use the top-level folder.
    return Path(__file__).resolve().parents[2] / "grammars" / GRAMMAR_NAME


@functools.cache
def lark_parser() -> Lark:
    """The one LALR parser of this process (building it takes a few tens of milliseconds).

    The transformer runs inside the parser (no parse tree), so positions come from tokens
    and ``propagate_positions`` would have nothing to do. Lexer callbacks tell it where
    blocks and pieces open, so it can check each entry as soon as it is reduced.
    """
    return Lark(
        grammar_path().read_text(encoding="utf-8"),
        parser="lalr",
        transformer=_TO_AST,
        lexer_callbacks={
            "SEED": _TO_AST.seed_token,
            "PIECE": _TO_AST.piece_token,
            "NAME": _TO_AST.name_token,
            "LBRACE": _TO_AST.open_block,
            "MODULE": _TO_AST.node_token,
            "CHAIN": _TO_AST.node_token,
        },
        maybe_placeholders=True,
    )


def tok_span(tok: Token) -> Span:
    """The span of one token."""
    return Span(tok.line or 1, tok.column or 1, tok.end_line, tok.end_column)


def _block(children: list) -> ast.Block | None:
    """The optional block among a rule's children (`x?` leaves no placeholder)."""
    last = children[-1]
    return last if isinstance(last, ast.Block) else None


#: A backslash and the character it escapes (the STRING terminal has no other escapes).
_ESCAPE = re.compile(r"\\(.)", re.DOTALL)


def _unquote(tok: Token) -> str:
    """The string's text: each backslash escape becomes the character after it (one regex
    split, not a Python step per character or per escape: 9 MB in a fraction of a second).
    ``split`` keeps the captured characters between the pieces: joined, they are the text."""
    return "".join(_ESCAPE.split(str(tok)[1:-1]))


def _join(first: Span, last: Span) -> Span:
    return Span(first.line, first.column, last.end_line, last.end_column)


@dataclass
class _Item:
    """A top-level item as the lexer saw it: where it starts, its name, its parameters."""

    start: int
    piece: str | None = None  # None for the seed
    params: list[str] = field(default_factory=list)


@dataclass
class _Early:
    """What one parse has seen so far, for the checks made as soon as a rule is reduced."""

    active: bool = False  # False while only lexing (the syntax-error catalogue does)
    seed_next: bool = False  # the next '{' opens the seed's block
    blocks: list[tuple[bool, dict[str, Span]]] = field(default_factory=list)  # open blocks
    pieces: dict[str, Span] = field(default_factory=dict)
    # The last two top-level items: (start offset, piece name or None for the seed, its
    # parameters so far). A rule is reduced when the token after it has been read, which may
    # be the keyword of the next item, so a name looks up the item it lies in by offset.
    items: list[_Item] = field(default_factory=list)
    name_next: bool = False  # the next NAME is a piece's name
    nodes: int = 0
    terms: int = 0


class _ToAst(Transformer):
    """Builds the AST bottom-up, called by the LALR parser at each reduction.

    Running inside the parser means no parse tree is built and nothing recurses, so large and
    deeply nested sources are cheap. Spans come from the tokens each rule keeps (keywords,
    names, braces, parentheses), which cover every place an error or the formatter needs.

    What can be said of an entry, a name or a number from the text before it is said as soon
    as the rule is reduced (sides, duplicate pieces, unknown names, the size limits), so a
    file that will be refused is never held whole. ``shapec.dsl.check`` says it again for
    ASTs built otherwise, and checks what needs the whole file (uses, arity, cycles).
    """

    def __init__(self) -> None:
        super().__init__()
        self.early = _Early()

    def reset(self, active: bool) -> None:
        self.early = _Early(active=active)

    # -- lexer callbacks: they run when a token is read, before the rules that follow it

    def _begin(self, tok: Token, piece: str | None) -> None:
        items = self.early.items
        items.append(_Item(tok.start_pos or 0, piece))
        del items[:-2]

    def piece_token(self, tok: Token) -> Token:
        if not self.early.active:
            return tok
        self._begin(tok, "?")
        self.early.name_next = True
        return tok

    def name_token(self, tok: Token) -> Token:
        if not self.early.active:
            return tok
        if self.early.name_next:
            self.early.items[-1].piece, self.early.name_next = str(tok), False
        return tok

    def seed_token(self, tok: Token) -> Token:
        if not self.early.active:
            return tok
        self.early.seed_next = True
        self._begin(tok, None)
        return tok

    def _item(self, tok: Token) -> _Item | None:
        """The top-level item a token lies in (None in the header)."""
        pos = tok.start_pos or 0
        for item in reversed(self.early.items):
            if item.start < pos:
                return item
        return None

    def open_block(self, tok: Token) -> Token:
        if not self.early.active:
            return tok
        self.early.blocks.append((self.early.seed_next, {}))
        self.early.seed_next = False
        return tok

    def node_token(self, tok: Token) -> Token:
        """``module`` and ``chain`` count when read: nested blocks reduce only at the end."""
        if not self.early.active:
            return tok
        self._node(tok)
        return tok

    def _node(self, tok: Token) -> None:
        if not self.early.active:  # the catalogue parses its examples with no checks
            return
        self.early.nodes += 1
        if self.early.nodes > MAX_NODES:
            raise SourceError(
                f"more than {MAX_NODES:,} modules, chains and piece uses in one file "
                f"(an organism has at most {MAX_NODES:,} modules)",
                tok_span(tok),
            )

    def _term(self, tok: Token) -> None:
        if not self.early.active:
            return
        self.early.terms += 1
        if self.early.terms > MAX_TERMS:
            raise SourceError(
                f"more than {MAX_TERMS:,} numbers and names in the expressions of one file",
                tok_span(tok),
            )

    def start(self, children: list) -> ast.OrganismFile:
        (name_tok, description, head), items = children[0], tuple(children[1:])
        return ast.OrganismFile(
            name=str(name_tok),
            description=description,
            items=items,
            span=head,
            name_span=tok_span(name_tok),
        )

    def header(self, children: list) -> tuple[Token, str | None, Span]:
        desc = _unquote(children[2]) if len(children) > 2 else None
        return children[1], desc, tok_span(children[0])

    def seed_def(self, children: list) -> ast.SeedDef:
        return ast.SeedDef(block=children[1], span=_join(tok_span(children[0]), children[1].span))

    def _piece(self, children: list) -> ast.PieceDef:
        name_tok = children[1]
        params: tuple[ast.Param, ...] = ()
        if len(children) > 3 and isinstance(children[2], tuple):
            params = children[2]
        body = children[-1]
        if isinstance(body, ast.Block):
            body = ast.ModuleNode(block=body, span=tok_span(name_tok))
        return ast.PieceDef(
            name=str(name_tok),
            params=params,
            body=body,
            span=tok_span(children[0]),
            name_span=tok_span(name_tok),
        )

    def piece_expr(self, children: list) -> ast.PieceDef:
        return self._done_piece(self._piece(children))

    def piece_block(self, children: list) -> ast.PieceDef:
        return self._done_piece(self._piece(children))

    def _done_piece(self, piece: ast.PieceDef) -> ast.PieceDef:
        early = self.early
        if not early.active:
            return piece
        if piece.name in early.pieces:
            raise defined_twice(piece.name, piece.name_span, early.pieces[piece.name])
        if len(early.pieces) >= MAX_PIECES:
            raise SourceError(f"more than {MAX_PIECES:,} pieces in one file", piece.name_span)
        early.pieces[piece.name] = piece.name_span
        return piece

    def params(self, children: list) -> tuple[ast.Param, ...]:
        return tuple(c for c in children if isinstance(c, ast.Param))

    def param(self, children: list) -> ast.Param:
        self._term(children[0])
        item = self._item(children[0]) if self.early.active else None
        if item is not None:
            item.params.append(str(children[0]))
        name = tok_span(children[0])
        default = children[1] if len(children) > 1 else None
        span = _join(name, default.span) if default is not None else name
        return ast.Param(name=str(children[0]), default=default, span=span)

    def block(self, children: list) -> ast.Block:
        if self.early.blocks:
            self.early.blocks.pop()
        entries = tuple(c for c in children if isinstance(c, ast.Entry))
        return ast.Block(entries=entries, span=_join(tok_span(children[0]), tok_span(children[-1])))

    def entry(self, children: list) -> ast.Entry:
        side_tok, node = children
        side = tok_span(side_tok)
        if self.early.active and self.early.blocks:
            seed, seen = self.early.blocks[-1]
            check_side(str(side_tok), side, seen, seed)
        return ast.Entry(side=str(side_tok), node=node, side_span=side, span=_join(side, node.span))

    def module(self, children: list) -> ast.ModuleNode:
        # Spans of modules and chains cover the head only, so carets stay on one line.
        return ast.ModuleNode(block=_block(children), span=tok_span(children[0]))

    def chain(self, children: list) -> ast.ChainNode:
        span = _join(tok_span(children[0]), children[1].span)
        return ast.ChainNode(length=children[1], block=_block(children), span=span)

    def use(self, children: list) -> ast.PieceUse:
        self._node(children[0])
        name = tok_span(children[0])
        if len(children) == 1:
            return ast.PieceUse(name=str(children[0]), span=name)
        args, close = children[1]
        return ast.PieceUse(name=str(children[0]), args=args, span=_join(name, close))

    def args(self, children: list) -> tuple[tuple[ast.Expr, ...], Span]:
        exprs = tuple(c for c in children if c is not None and not isinstance(c, Token))
        return exprs, tok_span(children[-1])

    def atom(self, children: list) -> ast.Expr:
        return children[1]  # ( expr )

    def _binop(self, op: str, children: list) -> ast.BinOp:
        left, right = children
        return ast.BinOp(op=op, left=left, right=right, span=_join(left.span, right.span))

    def add(self, children: list) -> ast.BinOp:
        return self._binop("+", children)

    def sub(self, children: list) -> ast.BinOp:
        return self._binop("-", children)

    def mul(self, children: list) -> ast.BinOp:
        return self._binop("*", children)

    def number(self, children: list) -> ast.Number:
        tok = children[0]
        self._term(tok)
        digits = str(tok).lstrip("0")
        if len(digits) > len(str(MAX_NUMBER)) or (digits and int(digits) > MAX_NUMBER):
            raise SourceError(
                f"number too large ({len(digits):,} digits): numbers are at most {MAX_NUMBER:,}",
                tok_span(tok),
            )
        return ast.Number(value=int(digits or "0"), span=tok_span(tok))

    def var(self, children: list) -> ast.Var:
        tok = children[0]
        self._term(tok)
        item = self._item(tok) if self.early.active else None
        if item is not None and (item.piece is None or tok not in item.params):
            params = None if item.piece is None else set(item.params)
            raise SourceError(unknown_name_message(str(tok), params, item.piece), tok_span(tok))
        return ast.Var(name=str(tok), span=tok_span(tok))


_TO_AST = _ToAst()
_PARSE_LOCK = threading.Lock()


def parse_raw(text: str) -> ast.OrganismFile:
    """Parse to the AST; lark's own exceptions propagate (the catalogue uses this)."""
    parser = lark_parser()
    with _PARSE_LOCK:  # one transformer (and its early-check state) per process
        _TO_AST.reset(active=True)
        try:
            return parser.parse(text)  # type: ignore[return-value]
        finally:
            _TO_AST.reset(active=False)


def parse_text(text: str, path: str | Path = "<string>") -> ast.OrganismFile:
    """Parse organism source into its AST; a syntax error becomes a ``SourceError``."""
    try:
        return parse_raw(text)
    except UnexpectedInput as exc:
        raise syntax_error(exc, text, lark_parser()).with_source(path, text) from None
    except SourceError as err:  # found early, while parsing
        raise err.with_source(path, text) from None


def read_source(path: Path) -> str:
    """The text of a source file (BOM dropped, at most ``MAX_SOURCE_BYTES``), or a
    ``SourceError`` saying why it cannot be read."""
    return read_text(path, MAX_SOURCE_BYTES)
