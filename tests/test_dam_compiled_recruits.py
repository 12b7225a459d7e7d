"""A DAM run above 200 robots plans with the compiled lattice query and checks the path ahead
with the compiled kernels; the same run with the Python planner and numpy checks is the same
run, bit for bit."""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Any

import pytest

from shapec.compiler.load import compile_file
from shapec.formers.dam import harness
from shapec.formers.dam.config import DamConfig
from shapec.formers.dam.harness import run_dam
from shapec.sim.lattice_approach import LatticePlanner

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


@pytest.mark.slow
def test_compiled_recruits_give_the_same_run(monkeypatch: pytest.MonkeyPatch) -> None:
    org = compile_file(EXAMPLES / "cross.org")
    cfg = dataclasses.replace(DamConfig(), robots=240, timeout=60.0)
    compiled = LatticePlanner._solve_compiled
    calls = []

    def counted(self: LatticePlanner, *args: Any) -> Any:
        calls.append(1)
        return compiled(self, *args)

    monkeypatch.setattr(LatticePlanner, "_solve_compiled", counted)
    fast = run_dam(org, cfg, 3)
    queries = len(calls)
    monkeypatch.setattr(harness, "KERNEL_MIN", 10**9)  # the planners' Python, numpy checks
    ref = run_dam(org, cfg, 3)
    assert queries > 0 and len(calls) == queries  # the first run's queries were compiled
    assert (fast.status, fast.sim_time) == (ref.status, ref.sim_time)
    assert fast.final_cells == ref.final_cells
    assert fast.organism_stats == ref.organism_stats
    assert fast.robot_stats == ref.robot_stats
