"""Where a command's text result goes: stdout, or a file written atomically (never half-written)."""

from __future__ import annotations

from pathlib import Path

import typer


def emit(text: str, out: Path | None, *, force: bool) -> None:
    """Print ``text``, or write it to ``out`` through a temp file (refusing to overwrite
    without ``force``)."""
    if out is None:
        typer.echo(text, nl=False)
        return
    from shapec.runs import atomic_write_text

    atomic_write_text(out, text, force=force)
