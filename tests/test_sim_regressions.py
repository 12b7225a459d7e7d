"""Whole-run regressions of the simulator found through the DAM former."""

from __future__ import annotations

from pathlib import Path

from shapec.compiler.load import compile_file
from shapec.formers.base import FormTask
from shapec.formers.dam.faults import parse_faults
from shapec.formers.dam.former import build_config
from shapec.formers.dam.harness import run_dam
from shapec.formers.dam.options import DamOptions

CROSS = Path(__file__).resolve().parent.parent / "examples" / "cross.org"


def test_stale_arbiter_between_docked_robots_is_no_overlap() -> None:
    # Cross, seed 15, strong sensor noise: an arbiter cached while robot 8 was still free
    # outlived its docking beside the seed and reported a depth of -44.5, so the validator
    # rejected a good run ("bodies overlapped by 44.454").
    cfg = build_config(FormTask(compile_file(CROSS)), DamOptions())
    faults = parse_faults(["range_noise=0.1", "bearing_noise=6"])
    result = run_dam(compile_file(CROSS), cfg, 15, faults=faults)
    assert result.status == "formed"
    assert result.max_overlap < 0.25
