"""The registry of formers: the one place that names them; the CLI and the sweeps use it.

Each entry names a former's options class (light: the CLI builds its flags from it at start-up),
its Former object (imported only when a run needs it) and the function that turns a finished
run into the former's columns of a sweep table. Adding a former means adding an
entry here and its package under ``shapec.formers``; nothing else changes.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from shapec.errors import OptionError
from shapec.formers.base import Former, FormResult


@dataclass(frozen=True)
class Entry:
    """One former: its name, a line saying what it is, where its options and code live."""

    name: str
    description: str
    options: str  # "module:Class"
    former: str  # "module:object"
    row: str = ""  # "module:function": FormResult -> the former's sweep columns


ENTRIES: tuple[Entry, ...] = (
    Entry(
        "dam", "Distributed Autonomous Morphogenesis: each robot its own state machine",
        "shapec.formers.dam.options:DamOptions", "shapec.formers.dam.former:FORMER",
        "shapec.formers.dam.row:sweep_row",
    ),
    Entry(
        "astar", "central grid planning: the thesis' joint A* or the scalable planner",
        "shapec.formers.astar.options:AstarOptions", "shapec.formers.astar.former:FORMER",
        "shapec.formers.astar.row:sweep_row",
    ),
)  # fmt: skip


def _load(target: str) -> Any:
    module, _, attr = target.partition(":")
    return getattr(importlib.import_module(module), attr)


def names() -> tuple[str, ...]:
    return tuple(e.name for e in ENTRIES)


def entry(name: str, option: str = "--algo") -> Entry:
    """The entry called ``name``, or an OptionError naming ``option``."""
    for e in ENTRIES:
        if e.name == name:
            return e
    raise OptionError(option, f"unknown former {name!r}; choose {', '.join(names())}")


def options_type(name: str) -> type:
    return _load(entry(name).options)


def get(name: str) -> Former:
    """The Former called ``name`` (imports its package)."""
    return _load(entry(name).former)


def sweep_row(name: str) -> Callable[[FormResult], dict[str, Any]] | None:
    """The function giving former ``name``'s sweep columns of a finished run, or None when
    it declares none (then a sweep keeps the statistics' scalars)."""
    target = entry(name).row
    return _load(target) if target else None
