"""The ShapecError hierarchy: every error a user can cause, printable without a traceback.

The CLI catches ``ShapecError`` only; anything else is a bug and keeps its traceback.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path


@dataclass(frozen=True)
class Span:
    """A place in a source file: 1-based line and column, end exclusive (lark's convention)."""

    line: int
    column: int
    end_line: int | None = None
    end_column: int | None = None


class ShapecError(Exception):
    """Base of all user-facing errors; ``str(err)`` is the complete message.

    Exit codes follow one table for every command (README, "Exit codes"): an error in an
    option or an input file is 2; a problem that cannot be solved as posed is 1.
    """

    exit_code: int = 2

    def render(self) -> str:
        """The full text shown to the user (may span several lines)."""
        return str(self)


class OptionError(ShapecError):
    """A command-line option with an invalid value; the message names the option."""

    exit_code = 2

    def __init__(self, option: str, message: str) -> None:
        super().__init__(f"error: {option}: {message}")
        self.option = option
        self.detail = message


@dataclass
class Note:
    """A secondary place an error points at (e.g. the other module in an overlap)."""

    span: Span
    message: str


class SourceError(ShapecError):
    """An error in a DSL source file, rendered as ``FILE:LINE:COL: error: WHAT`` plus a caret."""

    severity = "error"

    def __init__(
        self,
        message: str,
        span: Span,
        *,
        path: str | Path = "<string>",
        text: str | None = None,
        notes: list[Note] | None = None,
    ) -> None:
        super().__init__(message)
        self.message = message
        self.span = span
        self.path = str(path)
        self.text = text
        self.notes: list[Note] = notes or []

    def with_source(self, path: str | Path, text: str) -> SourceError:
        """The same error, attached to the file it came from (for the caret line)."""
        self.path, self.text = str(path), text
        return self

    def _excerpt(self, span: Span) -> str:
        if self.text is None:
            return ""
        lines = self.text.splitlines()
        if not 1 <= span.line <= len(lines):
            return ""
        src = lines[span.line - 1].expandtabs(1)
        width = 1
        if span.end_line == span.line and span.end_column and span.end_column > span.column:
            width = span.end_column - span.column
        caret = " " * (span.column - 1) + "^" + "~" * (width - 1)
        return f"\n    {src}\n    {caret}"

    def render(self) -> str:
        where = f"{self.path}:{self.span.line}:{self.span.column}"
        head = f"{where}: {self.severity}: {self.message}"
        parts = [head + self._excerpt(self.span)]
        for note in self.notes:
            s = note.span
            parts.append(
                f"{self.path}:{s.line}:{s.column}: note: {note.message}" + self._excerpt(s)
            )
        return "\n".join(parts)

    def __str__(self) -> str:
        return self.render()


class SourceWarning(SourceError):
    """A diagnostic that does not stop a command: ``FILE:LINE:COL: warning: WHAT``."""

    severity = "warning"

    def as_error(self) -> SourceError:
        """The same diagnostic as an error (``--strict``)."""
        err = SourceError(self.message, self.span, path=self.path, text=self.text, notes=self.notes)
        return err


class InfeasibleError(ShapecError):
    """A problem that cannot be solved as posed (blocked goal, too few robots, ...)."""

    exit_code = 1
