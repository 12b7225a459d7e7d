"""The example files that ship with shapec, and example names wherever a file is expected.

The examples (organisms, bitmaps, a MovingAI map and scenario, a sweep spec) live in the
repository's ``examples/`` folder, which the wheel carries as ``shapec/examples``. A bare name
such as ``cross`` (or ``cross.org``) that is not a file in the current folder means the
shipped example of that name, so commands work from any folder.
"""

from __future__ import annotations

import importlib.resources
import shutil
from pathlib import Path

#: The suffixes an example may have, in the order a bare name is tried.
SUFFIXES: tuple[str, ...] = (".org", ".txt", ".toml", ".map", ".scen")


def examples_dir() -> Path:
    """The shipped examples: inside the installed package, else the repository's examples/."""
    packaged = importlib.resources.files("shapec") / "examples"
    if packaged.is_dir():
        return Path(str(packaged))
    # Editable install or source tree: the wheel's force-include has not run.
    return Path(__file__).resolve().parents[1] / "examples"


def example_files() -> list[Path]:
    """Every shipped example file, sorted by name."""
    root = examples_dir()
    if not root.is_dir():
        return []
    return sorted(p for p in root.iterdir() if p.is_file() and p.suffix in SUFFIXES)


def find_example(name: str, suffixes: tuple[str, ...] = SUFFIXES) -> Path | None:
    """The shipped example called ``name`` (``cross`` or ``cross.org``), or None.

    A name with a folder in it is never an example name.
    """
    if not name or "/" in name or "\\" in name:
        return None
    root = examples_dir()
    candidates = [root / name] if Path(name).suffix in suffixes else []
    candidates += [root / f"{name}{s}" for s in suffixes]
    return next((c for c in candidates if c.is_file()), None)


def resolve_file(path: Path | str, suffixes: tuple[str, ...] = SUFFIXES) -> Path:
    """``path`` itself when it is a file, else the shipped example it names, else ``path``
    unchanged (so the caller's 'cannot read' error names what was typed).

    Every caller wants a file, so a folder of an example's name (a ``gear/`` run folder in the
    working directory) does not hide the example; a folder with no example of its name is
    returned as is, and the caller's error says it is a folder."""
    path = Path(path)
    if path.is_file():
        return path
    found = find_example(str(path), suffixes)
    return found if found is not None else path


def copy_examples(paths: list[Path], dest: Path) -> list[Path]:
    """Copy shipped examples into ``dest`` (created if missing); existing files are kept.

    Returns the files written; a file already there is skipped, never overwritten.
    """
    dest.mkdir(parents=True, exist_ok=True)
    written: list[Path] = []
    for src in paths:
        target = dest / src.name
        if target.exists():
            continue
        shutil.copyfile(src, target)
        written.append(target)
    return written
