"""What a DAM run keeps between ticks stays bounded by what is going on now, not by the run's
history: a recruitment that ended (docked or given up) leaves no brain, beacon fix or sensor
frame behind, and a member that no longer calls keeps no beacon points (each as many as the
organism has modules: kept by every member, they grew with the square of its size)."""

from __future__ import annotations

from pathlib import Path

import pytest

from shapec.cli.import_ import imported_source
from shapec.compiler.ir import Organism
from shapec.compiler.load import compile_file, compile_text
from shapec.formers.dam.config import DamConfig
from shapec.formers.dam.harness import Harness

EXAMPLES = Path(__file__).resolve().parent.parent / "examples"


def block(side: int) -> Organism:
    text = ("#" * side + "\n") * side
    return compile_text(imported_source(text, Path(f"block{side}.txt")), f"block{side}.org")


def kept_only_for_now(h: Harness) -> None:
    ctrl = h.ctrl
    # Beacon fixes only for the robots being recruited now, each for its own brain.
    assert set(ctrl.fixes) <= set(ctrl.recruits)
    assert all(ctrl.fixes[i][0] is ctrl.recruits[i] for i in ctrl.fixes)
    idle = [b for b in ctrl.modules.values() if not b.sessions]
    assert idle
    assert all(b._points == () for b in idle)


@pytest.mark.parametrize(
    ("org", "cfg", "seed"),
    [
        (compile_file(EXAMPLES / "cross.org"), DamConfig(robots=10), 3),
        (block(5), DamConfig(recruit="parallel"), 0),
    ],
    ids=["cross-sequential", "block5-parallel"],
)
def test_a_run_keeps_no_finished_recruitment(org: Organism, cfg: DamConfig, seed: int) -> None:
    h = Harness(org, cfg, seed)
    mid: list[bool] = []

    def progress(t: float, docked: int) -> None:
        if docked >= len(org) // 2 and not mid:
            kept_only_for_now(h)  # mid-run: some recruits docked, others still on their way
            mid.append(True)

    result = h.run(progress)
    assert result.status == "formed"
    assert mid
    assert result.organism_stats["successful_recruits"] == len(org) - 1
    kept_only_for_now(h)
