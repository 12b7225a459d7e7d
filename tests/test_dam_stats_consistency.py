"""DAM statistics agree with the organism: robots.json, organism.json and summary.json say
the same as each other and as the final cells the validator read, with and without faults."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from typer.testing import CliRunner

from shapec.cli.main import app
from shapec.compiler.load import compile_file

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"
MODULE_STATES = {"InOrganism", "Recruitment", "Disassembly"}


def _run(tmp_path: Path, seed: int, faults: list[str]) -> Path:
    out = tmp_path / "runs"
    args = ["form", str(EXAMPLES / "cross.org"), "--seed", str(seed), "--no-record", "--quiet",
            "--out", str(out)]  # fmt: skip
    for f in faults:
        args += ["--fault", f]
    res = CliRunner().invoke(app, args)
    assert res.exit_code in (0, 1), res.output
    (folder,) = out.iterdir()
    return folder


@pytest.mark.parametrize("faults", [[], ["bus_loss=0.2"], ["loss=0.2"]], ids=str)
@pytest.mark.parametrize("seed", [1, 2, 4])
def test_robots_organism_and_summary_agree(tmp_path: Path, seed: int, faults: list[str]) -> None:
    folder = _run(tmp_path, seed, faults)
    robots = json.loads((folder / "robots.json").read_text())
    organism = json.loads((folder / "organism.json").read_text())
    summary = json.loads((folder / "summary.json").read_text())
    org = compile_file(EXAMPLES / "cross.org")

    assert [r["id"] for r in robots] == list(range(summary["robots"]))
    members = {r["id"]: r for r in robots if r["organism_id"] >= 0}
    for r in robots:  # in the organism <=> a module state
        assert (r["organism_id"] >= 0) == (r["state"] in MODULE_STATES), r
    ids = [r["organism_id"] for r in members.values()]
    assert len(set(ids)) == len(ids)  # each module once
    (seed_robot,) = [r for r in members.values() if r["organism_id"] == 0]
    cells = {}
    for r in members.values():  # each member sits on its module's cell
        cell = (round(r["x"] - seed_robot["x"]), round(r["y"] - seed_robot["y"]))
        assert cell == org.modules[r["organism_id"]].cell, r
        cells[r["organism_id"]] = cell
    assert sorted(cells.values()) == sorted(tuple(c) for c in summary["final_cells"])

    assert organism["status"] == summary["status"]
    assert organism["recruit_attempts"] == summary["recruit_attempts"]
    assert organism["redundant_recruits"] == summary["redundant_recruits"] >= 0
    assert organism["failed_recruits"] == organism["recruit_attempts"] - organism[
        "successful_recruits"
    ]
    assert organism["total_time_s"] == pytest.approx(summary["sim_time_s"])
    if summary["status"] == "formed":
        assert summary["valid"] is True
        assert len(members) == organism["modules"] == len(org)
        assert organism["successful_recruits"] == len(members) - 1
    else:
        assert len(members) <= len(org)
