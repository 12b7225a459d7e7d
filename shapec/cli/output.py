"""Where a command's result goes: stdout, or a file written atomically (never half-written).

Every command that writes a file says so in one line, ``wrote PATH``, and names the folders
it had to create for it (``(created PATH/)``): missing parent folders are made, never refused.
"""

from __future__ import annotations

from pathlib import Path

import typer


def emit(text: str, out: Path | None, *, force: bool) -> None:
    """Print ``text``, or write it to ``out`` through a temp file (refusing to overwrite
    without ``force``) and say so."""
    if out is None:
        typer.echo(text, nl=False)
        return
    write_file(out, text.encode("utf-8"), force=force)


def write_file(out: Path, data: bytes, *, force: bool, detail: str = "") -> None:
    """Write ``data`` to ``out`` atomically, then print ``wrote OUT (DETAIL; created DIR/)``."""
    from shapec.runs import atomic_write_bytes

    missing = first_missing_folder(out)
    atomic_write_bytes(out, data, force=force)
    typer.echo(wrote_line(out, detail, missing))


def first_missing_folder(path: Path) -> Path | None:
    """The outermost folder above ``path`` that does not exist yet (None if all do)."""
    missing = None
    for parent in path.parents:
        if parent.exists():
            break
        missing = parent
    return missing


def wrote_line(out: Path, detail: str = "", created: Path | None = None) -> str:
    """``wrote OUT``, with what was written and which folder was created, in parentheses."""
    notes = [n for n in (detail, f"created {created}/" if created is not None else "") if n]
    return f"wrote {out}" + (f" ({'; '.join(notes)})" if notes else "")
