"""Text -> AST: the cached LALR parser, the Transformer to frozen dataclasses, syntax errors.

The grammar is loaded once per process. Syntax errors are named from the catalogue in
``shapec.dsl.syntax_errors`` and raised as ``SourceError`` with the file, line and column.
"""

from __future__ import annotations

import functools
import importlib.resources
from pathlib import Path

from lark import Lark, Token, Transformer
from lark.exceptions import UnexpectedInput

from shapec.dsl import ast
from shapec.dsl.syntax_errors import syntax_error
from shapec.errors import SourceError, Span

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
    and ``propagate_positions`` would have nothing to do.
    """
    return Lark(
        grammar_path().read_text(encoding="utf-8"),
        parser="lalr",
        transformer=_ToAst(),
        maybe_placeholders=True,
    )


def tok_span(tok: Token) -> Span:
    """The span of one token."""
    return Span(tok.line or 1, tok.column or 1, tok.end_line, tok.end_column)


def _block(children: list) -> ast.Block | None:
    """The optional block among a rule's children (`x?` leaves no placeholder)."""
    last = children[-1]
    return last if isinstance(last, ast.Block) else None


def _unquote(tok: Token) -> str:
    body = str(tok)[1:-1]
    out: list[str] = []
    i = 0
    while i < len(body):
        c = body[i]
        if c == "\\" and i + 1 < len(body):
            i += 1
            c = body[i]
        out.append(c)
        i += 1
    return "".join(out)


def _join(first: Span, last: Span) -> Span:
    return Span(first.line, first.column, last.end_line, last.end_column)


class _ToAst(Transformer):
    """Builds the AST bottom-up, called by the LALR parser at each reduction.

    Running inside the parser means no parse tree is built and nothing recurses, so large and
    deeply nested sources are cheap. Spans come from the tokens each rule keeps (keywords,
    names, braces, parentheses), which cover every place an error or the formatter needs.
    """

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
        return self._piece(children)

    def piece_block(self, children: list) -> ast.PieceDef:
        return self._piece(children)

    def params(self, children: list) -> tuple[ast.Param, ...]:
        return tuple(c for c in children if isinstance(c, ast.Param))

    def param(self, children: list) -> ast.Param:
        name = tok_span(children[0])
        default = children[1] if len(children) > 1 else None
        span = _join(name, default.span) if default is not None else name
        return ast.Param(name=str(children[0]), default=default, span=span)

    def block(self, children: list) -> ast.Block:
        entries = tuple(c for c in children if isinstance(c, ast.Entry))
        return ast.Block(entries=entries, span=_join(tok_span(children[0]), tok_span(children[-1])))

    def entry(self, children: list) -> ast.Entry:
        side_tok, node = children
        side = tok_span(side_tok)
        return ast.Entry(side=str(side_tok), node=node, side_span=side, span=_join(side, node.span))

    def module(self, children: list) -> ast.ModuleNode:
        # Spans of modules and chains cover the head only, so carets stay on one line.
        return ast.ModuleNode(block=_block(children), span=tok_span(children[0]))

    def chain(self, children: list) -> ast.ChainNode:
        span = _join(tok_span(children[0]), children[1].span)
        return ast.ChainNode(length=children[1], block=_block(children), span=span)

    def use(self, children: list) -> ast.PieceUse:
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
        return ast.Number(value=int(children[0]), span=tok_span(children[0]))

    def var(self, children: list) -> ast.Var:
        return ast.Var(name=str(children[0]), span=tok_span(children[0]))


def parse_raw(text: str) -> ast.OrganismFile:
    """Parse to the AST; lark's own exceptions propagate (the catalogue uses this)."""
    return lark_parser().parse(text)  # type: ignore[return-value]


def parse_text(text: str, path: str | Path = "<string>") -> ast.OrganismFile:
    """Parse organism source into its AST; a syntax error becomes a ``SourceError``."""
    try:
        return parse_raw(text)
    except UnexpectedInput as exc:
        raise syntax_error(exc, text, lark_parser()).with_source(path, text) from None


def read_source(path: Path) -> str:
    """The text of a source file, or a ``SourceError`` saying why it cannot be read."""
    try:
        return Path(path).read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        reason = exc.strerror if isinstance(exc, OSError) and exc.strerror else str(exc)
        raise SourceError(f"cannot read the file: {reason}", Span(1, 1), path=path) from None
