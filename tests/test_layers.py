"""The layering rules: import contracts (pyproject.toml), the architecture doc, one lattice home."""

from __future__ import annotations

import ast
import re
import tomllib
from pathlib import Path

import pytest
from importlinter.cli import lint_imports

ROOT = Path(__file__).resolve().parents[1]


def test_import_contracts_are_kept(capsys: pytest.CaptureFixture[str]) -> None:
    code = lint_imports(config_filename=str(ROOT / "pyproject.toml"), no_cache=True, no_logo=True)
    out = capsys.readouterr().out
    assert code == 0, out
    assert "BROKEN" not in out and "0 broken" in out


def _doc_layers() -> list[set[str]]:
    """The modules of each row of docs/architecture.md's layer table, top row first."""
    doc = (ROOT / "docs" / "architecture.md").read_text(encoding="utf-8")
    rows = [
        re.split(r"(?<!\\)\|", line)[2] for line in doc.splitlines() if re.match(r"\| \d", line)
    ]
    return [set(re.findall(r"`shapec\.(\w+)`", row)) for row in rows]


def test_architecture_doc_layers_are_the_contracts_layers() -> None:
    """docs/architecture.md's layer table: the layers contract's rows, in its order."""
    config = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))
    contract = next(
        c
        for c in config["tool"]["importlinter"]["contracts"]
        if c["type"] == "layers" and c.get("containers") == ["shapec"]
    )
    expected = [{m.strip() for m in layer.split("|")} for layer in contract["layers"]]
    assert _doc_layers() == expected


def test_architecture_doc_places_every_top_level_module() -> None:
    """Every package and module directly under shapec has a row in the doc's layer table."""
    named = set().union(*_doc_layers())
    tree = {
        p.stem
        for p in (ROOT / "shapec").iterdir()
        if (p.suffix == ".py" and p.stem != "__init__") or (p / "__init__.py").is_file()
    }
    assert tree <= named, f"not in docs/architecture.md's layer table: {sorted(tree - named)}"


#: The lattice facts: defined in shapec.lattice only, imported from there only.
LATTICE_NAMES = frozenset(
    {"Cell", "Heading", "SEED_SIDES", "CHILD_SIDES", "SIDE_INDEX", "DIRECTIONS", "MAX_MODULES",
     "child_pose", "wrap", "wrap_array", "heading_angle"}
)  # fmt: skip


def test_lattice_facts_have_one_home() -> None:
    offenders: list[str] = []
    for path in sorted(ROOT.glob("shapec/**/*.py")) + sorted(ROOT.glob("benchmarks/*.py")):
        if path == ROOT / "shapec" / "lattice.py":
            continue
        where = path.relative_to(ROOT)
        for node in ast.parse(path.read_text(encoding="utf-8")).body:
            if isinstance(node, ast.FunctionDef | ast.ClassDef):
                names = {node.name, node.name.lstrip("_")}
            elif isinstance(node, ast.Assign | ast.AnnAssign):
                targets = node.targets if isinstance(node, ast.Assign) else [node.target]
                names = {t.id for t in targets if isinstance(t, ast.Name)}
            else:
                names = set()
            offenders += [f"{where}:{node.lineno}: defines {n}" for n in names & LATTICE_NAMES]
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if (
                isinstance(node, ast.ImportFrom)
                and (node.module or "").startswith("shapec")
                and node.module != "shapec.lattice"
            ):
                for alias in node.names:
                    if alias.name in LATTICE_NAMES:
                        offenders.append(
                            f"{where}:{node.lineno}: imports {alias.name} from {node.module}"
                        )
    assert offenders == [], "\n".join(offenders)
