"""Formability problems as source diagnostics: ``FILE:LINE:COL: warning: module 17 at (3, 4)
cannot be reached once modules 9 and 12 are docked``, with notes at the blocking modules."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

from shapec.compiler.formability import Formability, Problem
from shapec.compiler.ir import Organism
from shapec.dsl.expand import Origin, origin_notes
from shapec.errors import Note, ShapecError, SourceError, SourceWarning, Span

#: Blocking modules shown in notes (those written at one place share a note).
MAX_NOTED = 8


def _notes(org: Organism, problem: Problem) -> list[Note]:
    groups: dict[tuple, list[int]] = {}
    for b in problem.blockers[:MAX_NOTED]:
        span = org.modules[b].span or Span(1, 1)
        key = (span.line, span.column, getattr(span, "via", ()))
        groups.setdefault(key, []).append(b)
    out: list[Note] = []
    for ids in groups.values():
        first = org.modules[ids[0]]
        span = first.span or Span(1, 1)
        if len(ids) == 1 and ids[0] == problem.occupied_by:
            what = f"module {ids[0]} docks at {first.cell}, module {problem.module}'s approach cell"
        elif len(ids) == 1:
            what = f"module {ids[0]} docks at {first.cell}, beside the way in"
        else:
            if isinstance(span, Origin):
                span = replace(span, index=0, length=0)  # several modules of one chain
            names = ", ".join(str(b) for b in ids[:-1]) + f" and {ids[-1]}"
            what = f"modules {names} dock here, beside the way in"
        place, text, inner = origin_notes(span, what)
        out += [Note(place, text), *inner]
    return out


def diagnostic(org: Organism, problem: Problem) -> SourceWarning:
    """One problem as a warning at the module's source, with notes at its blockers."""
    mod = org.modules[problem.module]
    span, message, notes = origin_notes(mod.span or Span(1, 1), problem.message())
    return SourceWarning(message, span, notes=notes + _notes(org, problem))


def diagnostics(
    org: Organism, result: Formability, path: str | Path, text: str | None
) -> list[SourceWarning]:
    """Every problem of ``result`` as a warning attached to the source file."""
    out = []
    for p in result.problems:
        w = diagnostic(org, p)
        w.path, w.text = str(path), text
        out.append(w)
    return out


class NotFormable(ShapecError):
    """``--strict`` on an organism that is not provably formable: every diagnostic, as errors
    (exit 2: the input is refused)."""

    exit_code = 2

    def __init__(self, errors: list[SourceError], more: int) -> None:
        self.errors, self.more = errors, more
        super().__init__(self.render())

    def render(self) -> str:
        lines = [e.render() for e in self.errors]
        if self.more:
            lines.append(f"... and {self.more:,} more modules that cannot be reached")
        return "\n".join(lines)


#: Diagnostics shown before a command gives up counting them.
LIMIT = 20


def formability_warnings(
    org: Organism, path: str | Path | None, recruit: str = "sequential", text: str | None = None
) -> tuple[list[SourceWarning], int]:
    """The first ``LIMIT`` warnings for ``org`` (read from ``path``), and how many more."""
    from shapec.compiler.schedule import check

    result = check(org, recruit)
    if result.formable:
        return [], 0
    if text is None and path is not None:
        try:
            text = Path(path).read_text(encoding="utf-8")
        except (OSError, UnicodeDecodeError):
            text = None
    found = diagnostics(org, result, path or "<string>", text)
    return found[:LIMIT], max(len(found) - LIMIT, 0)


def refuse_unformable(
    org: Organism, path: str | Path, text: str | None, recruit: str = "sequential"
) -> None:
    """Raise ``NotFormable`` (exit 2) unless every module of ``org`` is reachable."""
    found, more = formability_warnings(org, path, recruit, text)
    if found:
        raise NotFormable([w.as_error() for w in found], more)
