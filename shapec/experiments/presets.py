"""Presets: sweep specs shipped with shapec (``presets/NAME.toml``) that redo the thesis' runs.

A preset is an ordinary sweep TOML file; adding one is adding a file. Its organisms are names
of shipped examples (``shapec.shipped``), so presets run from any folder.
"""

from __future__ import annotations

from pathlib import Path

from shapec.errors import OptionError
from shapec.experiments.spec import SweepSpec
from shapec.experiments.spec_file import parse_spec
from shapec.textfile import read_text

PRESET_DIR = Path(__file__).resolve().parent / "presets"


def preset_names() -> list[str]:
    """Every shipped preset, sorted."""
    return sorted(p.stem for p in PRESET_DIR.glob("*.toml"))


def preset_path(name: str) -> Path:
    path = PRESET_DIR / f"{name}.toml"
    if not path.is_file():
        raise OptionError(
            "--preset", f"unknown preset {name!r} (known: {', '.join(preset_names())})"
        )
    return path


def load_preset(name: str) -> SweepSpec:
    """The preset's sweep spec; organism names resolve to the shipped examples."""
    path = preset_path(name)
    return parse_spec(read_text(path), path)
