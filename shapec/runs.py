"""Run output folders and safe file writing: never overwrite a run, never leave half a file."""

from __future__ import annotations

import os
import re
import tempfile
from pathlib import Path

from shapec.errors import ShapecError

DEFAULT_RUNS_DIR = Path("runs")


def slug(text: str) -> str:
    """A file-name-safe form of a name (letters, digits, '-', '_')."""
    return re.sub(r"[^A-Za-z0-9_-]+", "-", text).strip("-") or "run"


def new_run_dir(parent: Path | None, name: str) -> Path:
    """Create and return a fresh folder ``parent/name`` (or ``name-2``, ``name-3``, ...).

    An existing folder is never reused, so no earlier run's files are touched.
    """
    base = parent if parent is not None else DEFAULT_RUNS_DIR
    base.mkdir(parents=True, exist_ok=True)
    stem = slug(name)
    for k in range(1, 100_000):
        path = base / (stem if k == 1 else f"{stem}-{k}")
        try:
            path.mkdir()
        except FileExistsError:
            continue
        return path
    raise ShapecError(f"error: too many runs named {stem!r} in {base}")


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def atomic_write_bytes(path: Path, data: bytes, *, force: bool = False) -> None:
    """Write ``data`` to ``path`` through a temporary file and a rename.

    Without ``force`` an existing file is an error and stays untouched; a folder in the way,
    or a place that cannot be written, is a ShapecError naming the path (even with ``force``).
    """
    if path.is_dir():
        raise ShapecError(f"error: {path} is a folder, not a file")
    if path.exists() and not force:
        raise ShapecError(f"error: {path} exists; use --force to overwrite it")
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    except FileExistsError as err:  # a file where a parent folder should be
        raise ShapecError(f"error: cannot write {path}: {err.filename} is not a folder") from err
    except OSError as err:
        raise ShapecError(f"error: cannot write {path}: {err.strerror or err}") from err
    try:
        # mkstemp makes the file 0600; give it the permissions a plain open() would.
        os.chmod(tmp, 0o666 & ~_umask())
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def atomic_write_text(path: Path, text: str, *, force: bool = False) -> None:
    """``atomic_write_bytes`` for UTF-8 text."""
    atomic_write_bytes(path, text.encode("utf-8"), force=force)
