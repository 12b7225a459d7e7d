"""The import contracts in pyproject.toml (layers, no cycles, who may import rerun and typer)."""

from __future__ import annotations

from pathlib import Path

import pytest
from importlinter.cli import lint_imports

ROOT = Path(__file__).resolve().parents[1]


def test_import_contracts_are_kept(capsys: pytest.CaptureFixture[str]) -> None:
    code = lint_imports(config_filename=str(ROOT / "pyproject.toml"), no_cache=True, no_logo=True)
    out = capsys.readouterr().out
    assert code == 0, out
    assert "BROKEN" not in out and "0 broken" in out


def test_architecture_doc_places_every_top_level_module() -> None:
    """docs/architecture.md's layer table names each package and module directly under shapec."""
    doc = (ROOT / "docs" / "architecture.md").read_text(encoding="utf-8")
    table = [line for line in doc.splitlines() if line.startswith("| ") and "`shapec." in line]
    named = {
        word.strip("`") for line in table for word in line.split() if word.startswith("`shapec.")
    }
    tree = {
        f"shapec.{p.stem}"
        for p in (ROOT / "shapec").iterdir()
        if (p.suffix == ".py" and p.stem != "__init__") or (p / "__init__.py").is_file()
    }
    assert tree <= named, f"not in docs/architecture.md's layer table: {sorted(tree - named)}"
