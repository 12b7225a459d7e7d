"""Whole DAM runs pinned: a same-seed run must give the same summary, bit for bit.

The golden summaries in tests/golden/dam/runs.json are the ``--json`` summary (``shapec form
FILE --algo dam --seed S --json --no-record``, without the wall clock) of one run each, checked
by hand when they were written: each formed (or, for the wheel-lock case, ended infeasible
with the reason given) and the validator accepted it. A change to the model, the physics, the
sensors or the approach planner moves them on purpose; regenerate after such a change with
    SHAPEC_REGEN_GOLDEN=1 python -m pytest tests/test_dam_golden.py
and review the diff of tests/golden/dam/runs.json before committing it. A refactoring must
leave them as they are.
"""

from __future__ import annotations

import dataclasses
import json
import os
from pathlib import Path
from typing import Any

import pytest

from shapec.compiler.load import compile_file
from shapec.formers.dam.config import DamConfig, apply_params
from shapec.formers.dam.faults import parse_faults
from shapec.formers.dam.harness import Harness
from shapec.formers.dam.outputs import summary
from shapec.formers.dam.validate import validate

ROOT = Path(__file__).resolve().parents[1]
GOLDEN = Path(__file__).resolve().parent / "golden" / "dam" / "runs.json"

#: name -> (organism, seed, config changes, --param items, --fault items, --from organism)
RUNS: dict[str, tuple[str, int, dict[str, Any], list[str], list[str], str | None]] = {
    "cross-s0": ("cross", 0, {}, [], [], None),
    "hshape-s1": ("hshape", 1, {}, [], [], None),
    "cross-pcontrol": ("cross", 0, {"approach": "pcontrol"}, [], [], None),
    "cross-ompl": ("cross", 0, {"approach": "ompl"}, [], [], None),
    "hshape-parallel": ("hshape", 0, {"recruit": "parallel"}, [], [], None),
    "tshape-from-cross": ("tshape", 0, {}, [], [], "cross"),
    "cross-loss-lock": ("cross", 1, {}, [], ["loss=0.2", "lock=1"], None),
    "cross-obstacles": ("cross", 0, {}, ["obstacle_density=0.1"], [], None),
    "cross-infeasible": (
        "cross",
        0,
        {"robots": 8, "timeout": 60.0},
        [],
        ["lock=3", "lock_by=10"],
        None,
    ),
}


def _run(name: str) -> dict[str, Any]:
    shape, seed, changes, params, faults, source = RUNS[name]
    cfg = apply_params(dataclasses.replace(DamConfig(), **changes), params)
    src = compile_file(ROOT / "examples" / f"{source}.org") if source else None
    org = compile_file(ROOT / "examples" / f"{shape}.org")
    result = Harness(org, cfg, seed, source=src, faults=parse_faults(faults)).run()
    summ = summary(result, validate(result), None, 0.0)
    del summ["wall_s"]
    return summ


def _golden() -> dict[str, Any]:
    return json.loads(GOLDEN.read_text()) if GOLDEN.exists() else {}


@pytest.mark.parametrize("name", sorted(RUNS))
def test_same_seed_same_summary(name: str) -> None:
    got = json.loads(json.dumps(_run(name)))  # tuples become lists, as in the file
    if os.environ.get("SHAPEC_REGEN_GOLDEN"):
        golden = _golden()
        golden[name] = got
        GOLDEN.write_text(json.dumps(golden, indent=1, sort_keys=True) + "\n")
    golden = _golden()
    assert name in golden, f"no golden summary; run SHAPEC_REGEN_GOLDEN=1 pytest {__file__}"
    assert got == golden[name]


def test_every_golden_has_a_run() -> None:
    assert set(_golden()) == set(RUNS)
