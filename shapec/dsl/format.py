"""The canonical formatter: AST (plus the source's comments) -> canonical source text.

Canonical form: two-space indents, one entry per line, ``{`` at the end of the line that
opens a block, a short leaf block (up to three entries without blocks, no comments) on one
line as ``{ L: module, R: module }``, one blank line between top-level items, blank lines
inside blocks kept where the author had them. Comments stay where they were: a comment on
its own line goes before the next thing written after it, one at the end of a line stays
at the end of that line. Formatting then parsing gives the same AST, hence the same IR.
"""

from __future__ import annotations

from dataclasses import dataclass

from shapec.dsl import ast
from shapec.dsl.parser import lark_parser, parse_text

INDENT = "  "
INLINE_MAX_ENTRIES = 3
INLINE_MAX_WIDTH = 88
_PREC = {"+": 1, "-": 1, "*": 2}


@dataclass
class _Line:
    depth: int
    text: str
    origin: int  # source line it stands for (comments: their own line)
    closes: bool = False  # a closing '}' line
    opens: bool = False  # ends with '{'
    top: bool = False  # first line of a top-level item


@dataclass(frozen=True)
class Comment:
    line: int
    text: str
    trailing: bool  # code before it on the same line


def comments_of(text: str) -> list[Comment]:
    """The comments of a source text, in order (lexed with the grammar's own terminals)."""
    lines = text.splitlines()
    out = []
    for tok in lark_parser().lex(text, dont_ignore=True):
        if tok.type == "COMMENT":
            line = tok.line or 1
            before = lines[line - 1][: (tok.column or 1) - 1]
            out.append(Comment(line, str(tok).rstrip(), bool(before.strip())))
    return out


def format_expr(expr: ast.Expr, parent: int = 0, right: bool = False) -> str:
    """An expression with only the parentheses its tree needs (left-associative ops)."""
    if isinstance(expr, ast.Number):
        return str(expr.value)
    if isinstance(expr, ast.Var):
        return expr.name
    prec = _PREC[expr.op]
    text = f"{format_expr(expr.left, prec)} {expr.op} {format_expr(expr.right, prec, True)}"
    return f"({text})" if prec < parent or (right and prec == parent) else text


def _head(node: ast.Node) -> str:
    if isinstance(node, ast.ModuleNode):
        return "module"
    if isinstance(node, ast.ChainNode):
        return f"chain {format_expr(node.length)}"
    if node.args:
        return f"{node.name}({', '.join(format_expr(a) for a in node.args)})"
    return node.name


def _block_of(node: ast.Node) -> ast.Block | None:
    block = node.block if isinstance(node, ast.ModuleNode | ast.ChainNode) else None
    return block if block is not None and block.entries else None


class _Writer:
    def __init__(self, comments: list[Comment]) -> None:
        self.lines: list[_Line] = []
        self.own_line = {c.line for c in comments if not c.trailing}
        self.trailing = {c.line for c in comments if c.trailing}

    def inline(self, block: ast.Block, prefix: str) -> str | None:
        """The block on one line, if it is short, has leaves only and no comments inside."""
        entries = block.entries
        if len(entries) > INLINE_MAX_ENTRIES or any(_block_of(e.node) for e in entries):
            return None
        start, end = block.span.line, block.span.end_line or block.span.line
        # Comments at the end of the first or last line can follow the one-liner.
        if any(start <= c <= end for c in self.own_line) or any(
            start < c < end for c in self.trailing
        ):
            return None
        text = prefix + " { " + ", ".join(f"{e.side}: {_head(e.node)}" for e in entries) + " }"
        return text if len(text) <= INLINE_MAX_WIDTH else None

    def tree(self, head: str, block: ast.Block | None, depth: int, origin: int, top: bool,
             may_inline: bool) -> None:  # fmt: skip
        """``head`` then its block, nested blocks written without recursion."""
        if block is None or not block.entries:
            empty = " {}" if block is not None and head == "seed" else ""
            self.lines.append(_Line(depth, head + empty, origin, top=top))
            return
        short = self.inline(block, head) if may_inline else None
        if short is not None:
            self.lines.append(_Line(depth, short, origin, top=top))
            return
        self.lines.append(_Line(depth, head + " {", origin, opens=True, top=top))
        stack = [(iter(block.entries), depth + 1, block)]
        while stack:
            entries, d, owner = stack[-1]
            entry = next(entries, None)
            if entry is None:
                stack.pop()
                end = owner.span.end_line or owner.span.line
                self.lines.append(_Line(d - 1, "}", end, closes=True))
                continue
            text = f"{entry.side}: {_head(entry.node)}"
            inner = _block_of(entry.node)
            short = self.inline(inner, text) if inner is not None else None
            if inner is None or short is not None:
                self.lines.append(_Line(d, short or text, entry.span.line))
            else:
                self.lines.append(_Line(d, text + " {", entry.span.line, opens=True))
                stack.append((iter(inner.entries), d + 1, inner))

    def item(self, item: ast.PieceDef | ast.SeedDef) -> None:
        if isinstance(item, ast.SeedDef):
            self.tree("seed", item.block, 0, item.span.line, True, may_inline=False)
            return
        head = f"piece {item.name}"
        if item.params:
            params = [
                p.name if p.default is None else f"{p.name} = {format_expr(p.default)}"
                for p in item.params
            ]
            head += f"({', '.join(params)})"
        body = item.body
        if isinstance(body, ast.ModuleNode) and _block_of(body) is not None:
            self.tree(head, body.block, 0, item.span.line, True, may_inline=True)
        else:
            self.tree(f"{head} = {_head(body)}", _block_of(body), 0, item.span.line, True, True)


def _quote(text: str) -> str:
    return '"' + text.replace("\\", "\\\\").replace('"', '\\"') + '"'


def _place_comments(lines: list[_Line], comments: list[Comment]) -> list[_Line]:
    out = list(lines)
    for c in comments:
        if c.trailing:
            at = [
                i for i, ln in enumerate(out) if ln.origin <= c.line and not ln.text.startswith("#")
            ]
            if at:
                i = max(at, key=lambda k: (out[k].origin, k))
                out[i] = _Line(out[i].depth, f"{out[i].text}  {c.text}", out[i].origin,
                               out[i].closes, out[i].opens, out[i].top)  # fmt: skip
                continue
        nxt = next((i for i, ln in enumerate(out) if ln.origin > c.line), len(out))
        depth = 0
        top = False
        if nxt < len(out):
            depth = out[nxt].depth + (1 if out[nxt].closes else 0)
            top, out[nxt].top = out[nxt].top, False
        out.insert(nxt, _Line(depth, c.text, c.line, top=top))
    return out


def _join(lines: list[_Line], source: list[str]) -> str:
    text: list[str] = []
    prev: _Line | None = None
    for ln in lines:
        if prev is not None:
            gap = source[prev.origin : ln.origin - 1]  # source lines strictly between
            blank = any(not s.strip() for s in gap) and not prev.opens and not ln.closes
            if ln.top or blank:
                text.append("")
        text.append(INDENT * ln.depth + ln.text)
        prev = ln
    return "\n".join(text) + "\n"


def format_ast(
    file: ast.OrganismFile, comments: list[Comment] | None = None, source: str = ""
) -> str:
    """Canonical source for a parsed file; ``comments`` and ``source`` keep comments/blanks."""
    comments = comments or []
    w = _Writer(comments)
    header = f"organism {file.name}"
    if file.description is not None:
        header += " " + _quote(file.description)
    w.lines.append(_Line(0, header, file.name_span.line))
    for item in file.items:
        w.item(item)
    return _join(_place_comments(w.lines, comments), source.splitlines())


def format_source(text: str, path: str = "<string>") -> str:
    """The canonical form of organism source text (raises ``SourceError`` if it doesn't parse)."""
    tree = parse_text(text, path)
    return format_ast(tree, comments_of(text), text)
