"""Text -> AST: the cached LALR parser, the Transformer to frozen dataclasses, syntax errors.

The grammar is loaded once per process. Syntax errors are named from the catalogue in
``shapec.dsl.syntax_errors`` and raised as ``SourceError`` with the file, line and column.
"""

from __future__ import annotations

import functools
import importlib.resources
from pathlib import Path

from lark import Lark, Token, Transformer_NonRecursive, v_args
from lark.exceptions import UnexpectedInput
from lark.tree import Meta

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
    """The one LALR parser of this process (building it takes a few tens of milliseconds)."""
    return Lark(
        grammar_path().read_text(encoding="utf-8"),
        parser="lalr",
        propagate_positions=True,
        maybe_placeholders=True,
    )


def _meta_span(meta: Meta) -> Span:
    return Span(meta.line, meta.column, meta.end_line, meta.end_column)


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


@v_args(meta=True)
class _ToAst(Transformer_NonRecursive):
    """Builds the AST bottom-up (non-recursive, so deeply nested sources are fine)."""

    def start(self, meta: Meta, children: list) -> ast.OrganismFile:
        (name_tok, description), items = children[0], tuple(children[1:])
        return ast.OrganismFile(
            name=str(name_tok),
            description=description,
            items=items,
            span=_meta_span(meta),
            name_span=tok_span(name_tok),
        )

    def header(self, meta: Meta, children: list) -> tuple[Token, str | None]:
        desc = _unquote(children[2]) if len(children) > 2 else None
        return children[1], desc

    def seed_def(self, meta: Meta, children: list) -> ast.SeedDef:
        return ast.SeedDef(block=children[1], span=_meta_span(meta))

    def _piece(self, meta: Meta, children: list) -> ast.PieceDef:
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
            span=_meta_span(meta),
            name_span=tok_span(name_tok),
        )

    def piece_expr(self, meta: Meta, children: list) -> ast.PieceDef:
        return self._piece(meta, children)

    def piece_block(self, meta: Meta, children: list) -> ast.PieceDef:
        return self._piece(meta, children)

    def params(self, meta: Meta, children: list) -> tuple[ast.Param, ...]:
        return tuple(c for c in children if c is not None)

    def param(self, meta: Meta, children: list) -> ast.Param:
        default = children[1] if len(children) > 1 else None
        return ast.Param(name=str(children[0]), default=default, span=_meta_span(meta))

    def block(self, meta: Meta, children: list) -> ast.Block:
        entries = tuple(c for c in children if isinstance(c, ast.Entry))
        return ast.Block(entries=entries, span=_meta_span(meta))

    def entry(self, meta: Meta, children: list) -> ast.Entry:
        side_tok, node = children
        return ast.Entry(
            side=str(side_tok), node=node, side_span=tok_span(side_tok), span=_meta_span(meta)
        )

    def module(self, meta: Meta, children: list) -> ast.ModuleNode:
        # Spans of modules and chains cover the head only, so carets stay on one line.
        return ast.ModuleNode(block=_block(children), span=tok_span(children[0]))

    def chain(self, meta: Meta, children: list) -> ast.ChainNode:
        head, length = tok_span(children[0]), children[1].span
        span = Span(head.line, head.column, length.end_line, length.end_column)
        return ast.ChainNode(length=children[1], block=_block(children), span=span)

    def use(self, meta: Meta, children: list) -> ast.PieceUse:
        args = children[1] if len(children) > 1 else ()
        return ast.PieceUse(name=str(children[0]), args=args, span=_meta_span(meta))

    def args(self, meta: Meta, children: list) -> tuple[ast.Expr, ...]:
        return tuple(c for c in children if c is not None)

    def _binop(self, op: str, meta: Meta, children: list) -> ast.BinOp:
        return ast.BinOp(op=op, left=children[0], right=children[1], span=_meta_span(meta))

    def add(self, meta: Meta, children: list) -> ast.BinOp:
        return self._binop("+", meta, children)

    def sub(self, meta: Meta, children: list) -> ast.BinOp:
        return self._binop("-", meta, children)

    def mul(self, meta: Meta, children: list) -> ast.BinOp:
        return self._binop("*", meta, children)

    def number(self, meta: Meta, children: list) -> ast.Number:
        return ast.Number(value=int(children[0]), span=_meta_span(meta))

    def var(self, meta: Meta, children: list) -> ast.Var:
        return ast.Var(name=str(children[0]), span=_meta_span(meta))


def parse_raw(text: str) -> object:
    """Parse to a lark tree; lark's own exceptions propagate (the catalogue uses this)."""
    return lark_parser().parse(text)


def parse_text(text: str, path: str | Path = "<string>") -> ast.OrganismFile:
    """Parse organism source into its AST; a syntax error becomes a ``SourceError``."""
    try:
        tree = parse_raw(text)
    except UnexpectedInput as exc:
        raise syntax_error(exc, text, parse_raw).with_source(path, text) from None
    return _ToAst().transform(tree)  # type: ignore[arg-type]


def parse_file(path: Path) -> tuple[str, ast.OrganismFile]:
    """Read and parse a file; unreadable files are a ``SourceError`` naming the file."""
    return (text := read_source(path)), parse_text(text, path)


def read_source(path: Path) -> str:
    """The text of a source file, or a ``SourceError`` saying why it cannot be read."""
    try:
        return Path(path).read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        reason = exc.strerror if isinstance(exc, OSError) and exc.strerror else str(exc)
        raise SourceError(f"cannot read the file: {reason}", Span(1, 1), path=path) from None
