"""``shapec form --algo astar`` and ``shapec plan`` end to end (JSON, text, errors, recording)."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import typer
from typer.testing import CliRunner

from shapec.cli import form, plan
from shapec.errors import ShapecError
from shapec.formers.astar.validate import validate_plan
from shapec.maps import read_map

ROOT = Path(__file__).resolve().parent.parent
EXAMPLES = ROOT / "examples"
DATA = Path(__file__).parent / "data"
KEYS = [
    "status",
    "planner",
    "heuristic",
    "robots",
    "expansions",
    "cost",
    "moves",
    "makespan",
    "sum_of_costs",
    "lower_bound_soc",
    "lower_bound_makespan",
    "plan_time_s",
    "max_robot_travel",
    "robots_never_moved",
    "valid",
    "final_cells",
]


@pytest.fixture(scope="module")
def app() -> typer.Typer:
    a = typer.Typer()
    form.register(a)
    plan.register(a)
    return a


def invoke(app: typer.Typer, *args: str) -> tuple[int, str]:
    res = CliRunner().invoke(app, list(args))
    if isinstance(res.exception, ShapecError):
        return res.exception.exit_code, res.exception.render()
    if res.exception is not None and not isinstance(res.exception, SystemExit):
        raise res.exception
    return res.exit_code, res.output


def test_form_json_has_every_key_and_a_valid_plan(app: typer.Typer) -> None:
    code, out = invoke(
        app, "form", str(EXAMPLES / "tshape.org"), "--algo", "astar", "--json", "--paths",
        "--no-record",
    )  # fmt: skip
    assert code == 0, out
    obj = json.loads(out)
    assert set(KEYS) <= set(obj)
    assert obj["status"] == "formed" and obj["detail"] == "exact"
    assert obj["valid"] is True and obj["robots"] == 6
    assert obj["cost"] == pytest.approx(0.2 * obj["moves"])
    assert obj["moves"] == obj["lower_bound_soc"]
    paths = np.array(obj["paths"])  # per robot, per step
    assert paths.shape == (6, obj["steps"] + 1, 2)
    assert sorted(map(tuple, paths[:, -1].tolist())) == sorted(map(tuple, obj["final_cells"]))


def test_form_text_report_shows_layouts_steps_and_statistics(app: typer.Typer) -> None:
    code, out = invoke(
        app, "form", str(EXAMPLES / "cross.org"), "--algo", "astar", "--start", "vertical",
        "--show-steps", "--no-record",
    )  # fmt: skip
    assert code == 0, out
    for text in ("start layout:", "end layout:", "step 1: robot", "total cost", "expansions",
                 "longest single-robot travel", "robots that never moved", "number of steps",
                 "planning time", "valid: yes"):  # fmt: skip
        assert text in out


def test_form_scalable_random_start_is_seeded(app: typer.Typer) -> None:
    args = ["form", str(EXAMPLES / "hshape.org"), "--algo", "astar", "--planner", "scalable",
            "--start", "random", "--seed", "5", "--json", "--paths", "--no-record"]  # fmt: skip
    a, b = invoke(app, *args), invoke(app, *args)
    assert a[0] == 0 and json.loads(a[1])["paths"] == json.loads(b[1])["paths"]
    obj = json.loads(a[1])
    assert obj["planner"] == "scalable" and obj["valid"]
    assert obj["makespan"] >= obj["lower_bound_makespan"]


def test_form_reconfiguration_and_rotation(app: typer.Typer) -> None:
    code, out = invoke(
        app, "form", str(EXAMPLES / "ishape.org"), "--algo", "astar", "--from",
        str(EXAMPLES / "hshape.org"), "--json", "--no-record",
    )  # fmt: skip
    assert code == 0 and json.loads(out)["valid"]
    code, out = invoke(
        app, "form", str(EXAMPLES / "snake.org"), "--algo", "astar", "--rotate", "90",
        "--at", "5,9", "--json", "--no-record",
    )  # fmt: skip
    assert code == 0
    xs = {x for x, _ in json.loads(out)["final_cells"]}
    assert xs == {5}  # a snake turned 90 degrees is a column


@pytest.mark.parametrize(
    ("args", "code", "what"),
    [
        (["--robots", "3"], 2, "too few robots"),
        (["--robots", "9"], 2, "--robots"),
        (["--at", "1,x"], 2, "--at"),
        (["--rotate", "45"], 2, "--rotate"),
        (["--heuristic", "nope"], 2, "--heuristic"),
        (["--planner", "nope"], 2, "--planner"),
        (["--start", "random", "--at", "0,0"], 1, "off the"),
        (["--start", "diagonal"], 2, "--start"),
        (["--map", str(DATA / "missing.map")], 2, "no such file"),
        (["--seed", "-1"], 2, "--seed: must not be negative"),
        (["--timeout", "nan"], 2, "--timeout: must be more than 0"),
    ],
)
def test_form_bad_input_is_a_clear_error(
    app: typer.Typer, args: list[str], code: int, what: str
) -> None:
    got, out = invoke(app, "form", str(EXAMPLES / "tshape.org"), "--algo", "astar",
                      "--no-record", *args)  # fmt: skip
    assert got == code and what in out, out


def test_form_on_a_map_with_scenario_starts(app: typer.Typer, tmp_path: Path) -> None:
    snake3 = tmp_path / "s3.org"
    snake3.write_text('organism s3 "three in a row"\n\nseed {\n  R: chain 2\n}\n')
    code, out = invoke(
        app, "form", str(snake3), "--algo", "astar", "--map", str(DATA / "astar-8x6.map"),
        "--starts", str(DATA / "astar-8x6.scen"), "--at", "4,3", "--json", "--no-record",
    )  # fmt: skip
    assert code == 0, out
    obj = json.loads(out)
    assert obj["valid"] and sorted(map(tuple, obj["final_cells"])) == [(4, 3), (5, 3), (6, 3)]


def test_plan_scenario_json_paths_check_independently(app: typer.Typer) -> None:
    code, out = invoke(
        app, "plan", "--map", str(DATA / "astar-8x6.map"), "--scen",
        str(DATA / "astar-8x6.scen"), "-k", "5", "--json", "--paths",
    )  # fmt: skip
    assert code == 0, out
    obj = json.loads(out)
    assert obj["valid"] and obj["robots"] == 5
    assert obj["sum_of_costs"] >= obj["lower_bound_soc"]
    # Scenario coordinates (x = column, y = row from the top) straight from the file.
    paths = np.transpose(np.array(obj["paths"]), (1, 0, 2))
    assert sorted(map(tuple, paths[0].tolist())) == [(0, 0), (0, 5), (1, 0), (4, 4), (7, 0)]
    grid = read_map(DATA / "astar-8x6.map")
    goals = [(7, 5), (6, 5), (1, 1), (5, 3), (4, 0)]
    assert validate_plan(grid, [tuple(c) for c in paths[0].tolist()], goals, paths).valid


def test_plan_bad_k(app: typer.Typer) -> None:
    code, out = invoke(app, "plan", "--map", str(DATA / "astar-8x6.map"), "--scen",
                       str(DATA / "astar-8x6.scen"), "-k", "9")  # fmt: skip
    assert code == 2 and "-k" in out


def test_record_and_stats_in_a_fresh_run_folder(app: typer.Typer, tmp_path: Path) -> None:
    code, out = invoke(app, "form", str(EXAMPLES / "tshape.org"), "--algo", "astar",
                       "--out", str(tmp_path), "--json")  # fmt: skip
    assert code == 0, out
    rec = Path(json.loads(out)["recording"])
    assert rec.is_file() and rec.stat().st_size > 0 and rec.parent.parent == tmp_path
    assert json.loads((rec.parent / "summary.json").read_text())["valid"] is True
    assert (rec.parent.name, rec.name) == ("tshape-astar-s0", "tshape.rrd")  # as DAM runs
    target = tmp_path / "x.rrd"
    assert invoke(app, "form", str(EXAMPLES / "tshape.org"), "--algo", "astar", "--record",
                  str(target))[0] == 0  # fmt: skip
    code, out = invoke(app, "form", str(EXAMPLES / "tshape.org"), "--algo", "astar",
                       "--record", str(target))  # fmt: skip
    assert code == 2 and "exists" in out
    for cmd in (["form", str(EXAMPLES / "tshape.org"), "--algo", "astar"],
                ["plan", "--map", str(DATA / "astar-8x6.map"), "--scen",
                 str(DATA / "astar-8x6.scen"), "-k", "2"]):  # fmt: skip
        code, out = invoke(app, *cmd, "--record", str(tmp_path), "--force")
        assert code == 2 and "is a folder, not a recording file" in out, out


def test_console_errors_have_no_traceback() -> None:
    cmd = [
        sys.executable,
        "-c",
        "from shapec.cli.main import run; run()",
        "form",
        str(EXAMPLES / "tshape.org"),
        "--algo",
        "astar",
        "--robots",
        "2",
        "--no-record",
    ]
    res = subprocess.run(cmd, capture_output=True, text=True, timeout=60)
    assert res.returncode == 2  # an input error (README, "Exit codes")
    assert "too few robots" in res.stderr and "Traceback" not in res.stderr


def test_timeout_exits_1_with_the_statistics_so_far(app: typer.Typer) -> None:
    code, out = invoke(app, "form", str(EXAMPLES / "tshape.org"), "--algo", "astar",
                       "--heuristic", "dijkstra", "--start", "vertical", "--timeout", "0.2",
                       "--json", "--no-record")  # fmt: skip
    assert code == 1
    obj = json.loads(out)
    assert obj["status"] == "timeout" and obj["expansions"] > 0 and obj["valid"] is None
    assert obj["lower_bound_soc"] == 11 and obj["cost"] is None


@pytest.mark.parametrize("planner", [None, "lacam"])
def test_plan_labelled_sends_each_agent_to_its_own_goal(app: typer.Typer, planner) -> None:
    extra = [] if planner is None else ["--planner", planner]
    code, out = invoke(
        app, "plan", "--map", str(DATA / "astar-8x6.map"), "--scen",
        str(DATA / "astar-8x6.scen"), "-k", "5", "--goals", "labelled", "--json", "--paths",
        *extra,
    )  # fmt: skip
    assert code == 0, out
    obj = json.loads(out)
    assert obj["valid"] and obj["goals"] == "labelled"
    assert obj["planner"] == (planner or "lacam")
    paths = np.transpose(np.array(obj["paths"]), (1, 0, 2))
    starts = [(0, 0), (1, 0), (0, 5), (7, 0), (4, 4)]
    goals = [(7, 5), (6, 5), (1, 1), (5, 3), (4, 0)]
    assert [tuple(c) for c in paths[0].tolist()] == starts
    assert [tuple(c) for c in paths[-1].tolist()] == goals
    grid = read_map(DATA / "astar-8x6.map")
    assert validate_plan(grid, starts, goals, paths, labelled=True).valid
    # The labelled bound: each agent's own distance (the scen's optimal lengths here).
    assert obj["lower_bound_soc"] == 12 + 10 + 5 + 5 + 4 <= obj["sum_of_costs"]
    assert obj["lower_bound_makespan"] == 12 <= obj["makespan"]


def test_plan_labelled_rejects_an_anonymous_planner(app: typer.Typer) -> None:
    code, out = invoke(app, "plan", "--map", str(DATA / "astar-8x6.map"), "--scen",
                       str(DATA / "astar-8x6.scen"), "-k", "2", "--goals", "labelled",
                       "--planner", "scalable")  # fmt: skip
    assert code == 2 and "--planner" in out and "lacam" in out
    code, out = invoke(app, "plan", "--map", str(DATA / "astar-8x6.map"), "--scen",
                       str(DATA / "astar-8x6.scen"), "-k", "2", "--goals", "mine")  # fmt: skip
    assert code == 2 and "--goals" in out
