"""Golden JSON of every example: `shapec compile FILE --format json` must not drift.

Regenerate after an intended change with:
    SHAPEC_REGEN_GOLDEN=1 python -m pytest tests/test_compiler_golden.py
and review the diff of tests/golden/ before committing it.
"""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from shapec.compiler.listing import dumps, json_report
from shapec.compiler.load import compile_file

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = sorted((ROOT / "examples").glob("*.org"))
GOLDEN = Path(__file__).resolve().parent / "golden"


@pytest.mark.parametrize("path", EXAMPLES, ids=lambda p: p.stem)
def test_golden_json(path: Path) -> None:
    got = dumps(json_report(compile_file(path)))
    golden = GOLDEN / f"{path.stem}.json"
    if os.environ.get("SHAPEC_REGEN_GOLDEN"):
        golden.write_text(got)
    assert golden.exists(), f"no golden file; run SHAPEC_REGEN_GOLDEN=1 pytest {__file__}"
    assert got == golden.read_text()


def test_every_golden_has_an_example() -> None:
    assert {g.stem for g in GOLDEN.glob("*.json")} == {p.stem for p in EXAMPLES}
