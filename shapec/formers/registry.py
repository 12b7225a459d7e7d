"""The registry of formers: the one place that names them; the CLI and the sweeps use it.

Each entry names a former's options class (light: the CLI builds its flags from it at start-up)
and its Former object (imported only when a run needs it). Adding a former means adding an
entry here and its package under ``shapec.formers``; nothing else changes.
"""

from __future__ import annotations

import importlib
from dataclasses import dataclass
from typing import Any

from shapec.errors import OptionError
from shapec.formers.base import Former


@dataclass(frozen=True)
class Entry:
    """One former: its name, a line saying what it is, where its options and code live."""

    name: str
    description: str
    options: str  # "module:Class"
    former: str  # "module:object"


ENTRIES: tuple[Entry, ...] = (
    Entry(
        "dam", "Distributed Autonomous Morphogenesis: each robot its own state machine",
        "shapec.formers.dam.options:DamOptions", "shapec.formers.dam.former:FORMER",
    ),
    Entry(
        "astar", "central grid planning: the thesis' joint A* or the scalable planner",
        "shapec.formers.astar.options:AstarOptions", "shapec.formers.astar.former:FORMER",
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
