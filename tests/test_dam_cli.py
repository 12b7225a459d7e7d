"""``shapec form --algo dam`` end to end: JSON summary, statistics files, errors, recording."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import pytest
from typer.testing import CliRunner

from shapec.cli.main import app

EXAMPLES = Path(__file__).resolve().parent.parent / "examples"
KEYS = {"status", "algo", "robots", "seed", "sim_time_s", "wall_s", "recruit_attempts",
        "redundant_recruits", "mean_distance", "valid", "final_cells", "recording"}  # fmt: skip


def form(*args: str):
    return CliRunner().invoke(app, ["form", *args])


def test_json_summary_and_statistics_files(tmp_path: Path):
    res = form(str(EXAMPLES / "snake.org"), "--algo", "dam", "--robots", "10", "--seed", "3",
               "--json", "--no-record", "--out", str(tmp_path))  # fmt: skip
    assert res.exit_code == 0, res.output
    s = json.loads(res.stdout)
    assert set(s) >= KEYS
    assert s["status"] == "formed" and s["algo"] == "dam" and s["valid"] is True
    assert s["recording"] is None and s["robots"] == 10 and s["seed"] == 3
    assert sorted(map(tuple, s["final_cells"])) == [(i, 0) for i in range(6)]
    out = Path(s["out_dir"])
    assert out.parent == tmp_path
    robots = list(csv.DictReader((out / "robots.csv").open()))
    assert len(robots) == 10 and {"distance_flocking_m", "time_recruiting_s"} <= set(robots[0])
    org = json.loads((out / "organism.json").read_text())
    assert org["name"] == "snake" and org["redundant_recruits"] == s["redundant_recruits"]
    again = form(str(EXAMPLES / "snake.org"), "--robots", "10", "--seed", "3", "--json",
                 "--no-record", "--out", str(tmp_path))  # fmt: skip
    s2 = json.loads(again.stdout)
    assert s2["out_dir"] != s["out_dir"]  # a new folder, the first one untouched
    assert s2["sim_time_s"] == s["sim_time_s"] and s2["mean_distance"] == s["mean_distance"]


@pytest.mark.parametrize(
    ("args", "words"),
    [
        (["--param", "warp=9"], "unknown parameter 'warp'"),
        (["--recruit", "swarmy"], "--recruit"),
        (["--approach", "fly"], "--approach"),
        (["--seed-at", "nowhere"], "--seed-at"),
        (["--start", "diagonal"], "--start"),
        (["--robots", "3"], "cannot form"),
        (["--timeout", "-1"], "--timeout"),
    ],
)
def test_bad_options_exit_nonzero_with_a_message(args, words, tmp_path: Path):
    res = form(str(EXAMPLES / "cross.org"), "--no-record", "--quiet", "--out", str(tmp_path),
               *args)  # fmt: skip
    assert res.exit_code != 0
    assert words in str(res.exception) or words in res.output
    assert not list(tmp_path.iterdir())  # nothing written


def test_recording_is_written_and_never_overwritten(tmp_path: Path):
    rrd = tmp_path / "run.rrd"
    args = [str(EXAMPLES / "tshape.org"), "--robots", "10", "--timeout", "20", "--quiet",
            "--record", str(rrd), "--out", str(tmp_path / "runs")]  # fmt: skip
    res = form(*args)
    assert res.exit_code in (0, 1), res.output  # 20 s may not be enough to finish
    assert rrd.exists() and rrd.stat().st_size > 0
    before = rrd.stat().st_mtime_ns
    res = form(*args)
    assert res.exit_code != 0 and rrd.stat().st_mtime_ns == before


def test_reconfiguration_from_the_command_line(tmp_path: Path):
    res = form(str(EXAMPLES / "tshape.org"), "--from", str(EXAMPLES / "cross.org"),
               "--robots", "10", "--json", "--no-record", "--out", str(tmp_path))  # fmt: skip
    assert res.exit_code == 0, res.output
    s = json.loads(res.stdout)
    assert s["status"] == "formed" and s["valid"] and s["kept_modules"] == 5


def test_a_folder_as_the_recording_is_refused_before_the_run(tmp_path: Path):
    res = form(str(EXAMPLES / "snake.org"), "--record", str(tmp_path), "--quiet",
               "--out", str(tmp_path / "runs"))  # fmt: skip
    assert res.exit_code != 0
    assert "is a folder" in str(res.exception) + res.output
    assert not (tmp_path / "runs").exists()  # refused before any run folder was made
