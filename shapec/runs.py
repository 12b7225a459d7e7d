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
    make_folder(base, f"cannot make a run folder in {base}")
    stem = slug(name)
    for k in range(1, 100_000):
        path = base / (stem if k == 1 else f"{stem}-{k}")
        try:
            path.mkdir()
        except FileExistsError:
            continue
        except OSError as err:
            raise ShapecError(f"error: cannot make a run folder in {base}: {err.strerror}") from err
        return path
    raise ShapecError(f"error: too many runs named {stem!r} in {base}")


def make_folder(folder: Path, what: str) -> None:
    """Make ``folder`` and its parents if need be, or raise a ShapecError ``error: WHAT: ...``."""
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except FileExistsError as err:  # a file where a folder should be
        raise ShapecError(f"error: {what}: {err.filename} is not a folder") from err
    except OSError as err:
        raise ShapecError(f"error: {what}: {err.strerror or err}") from err


def _umask() -> int:
    """The process's file-creation mask (reading it means setting it, so set it back)."""
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


def check_target(path: Path, force: bool, what: str = "file") -> None:
    """Refuse to write over a folder, or over an existing file without ``force``."""
    if path.is_dir():
        raise ShapecError(f"error: {path} is a folder, not a {what}")
    if path.exists() and not force:
        raise ShapecError(f"error: {path} exists; use --force to overwrite it")


def temp_beside(path: Path) -> tuple[int, Path]:
    """An open temporary file (descriptor, name) in ``path``'s folder, made if need be."""
    make_folder(path.parent, f"cannot write {path}")
    try:
        fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    except OSError as err:
        raise ShapecError(f"error: cannot write {path}: {err.strerror or err}") from err
    return fd, Path(tmp)


def publish(tmp: Path, path: Path) -> None:
    """Rename the finished ``tmp`` over ``path``, with the permissions a plain open() gives
    (mkstemp makes the file 0600)."""
    os.chmod(tmp, 0o666 & ~_umask())
    os.replace(tmp, path)


def atomic_write_bytes(path: Path, data: bytes, *, force: bool = False) -> None:
    """Write ``data`` to ``path`` through a temporary file and a rename.

    Without ``force`` an existing file is an error and stays untouched; a folder in the way,
    or a place that cannot be written, is a ShapecError naming the path (even with ``force``).
    """
    check_target(path, force)
    fd, tmp = temp_beside(path)
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
        publish(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


def atomic_write_text(path: Path, text: str, *, force: bool = False) -> None:
    """``atomic_write_bytes`` for UTF-8 text."""
    atomic_write_bytes(path, text.encode("utf-8"), force=force)
