"""Reading a text input file: a size limit checked before reading, a UTF-8 BOM dropped, and
decoding errors reported at their real line and column.

Every text input (organism sources, bitmaps, maps, scenarios, sweep specs) is read here, so
all of them accept the same files and fail in the same ``FILE:LINE:COL: error:`` form.
"""

from __future__ import annotations

import os
from pathlib import Path

from shapec.errors import SourceError, Span

BOM = "\ufeff"
#: Largest text input accepted (bytes); documented in README.md.
MAX_TEXT_BYTES = 10_000_000


def decode(data: bytes, path: str | Path = "<string>") -> str:
    """UTF-8 text without a leading BOM; an undecodable byte is a ``SourceError`` at its place."""
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as exc:
        start = exc.start
        line_start = data.rfind(b"\n", 0, start) + 1
        line = data.count(b"\n", 0, start) + 1
        column = len(data[line_start:start].decode("utf-8", errors="replace")) + 1
        if line == 1 and data.startswith(BOM.encode("utf-8")):
            column -= 1
        shown = data[start : exc.end].hex(" ")
        readable = data.decode("utf-8", errors="replace").removeprefix(BOM)
        raise SourceError(
            f"not UTF-8 text: cannot decode byte {shown} ({exc.reason})",
            Span(line, column),
            path=path,
            text=readable,
        ) from None
    return text.removeprefix(BOM)


def read_text(path: str | Path, limit: int = MAX_TEXT_BYTES) -> str:
    """The text of ``path``; a file larger than ``limit`` bytes is refused before it is read."""
    path = Path(path)
    try:
        with path.open("rb") as fh:
            size = os.fstat(fh.fileno()).st_size
            if size > limit:
                raise _too_large(path, f"{size / 1e6:,.1f} MB", limit)
            data = fh.read(limit + 1)  # a pipe or a growing file has no trustworthy size
    except OSError as exc:
        reason = exc.strerror or str(exc)
        reason = reason[:1].lower() + reason[1:]
        raise SourceError(f"cannot read the file: {reason}", Span(1, 1), path=path) from None
    if len(data) > limit:
        raise _too_large(path, f"more than {limit / 1e6:,.0f} MB", limit)
    return decode(data, path)


def _too_large(path: Path, size: str, limit: int) -> SourceError:
    return SourceError(
        f"the file is too large ({size}); text inputs are limited to {limit / 1e6:,.0f} MB",
        Span(1, 1),
        path=path,
    )
