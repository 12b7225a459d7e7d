"""``shapec report``: preset tables with the thesis' numbers beside ours, and PNG figures."""

from __future__ import annotations

import os
from pathlib import Path

import pytest
from typer.testing import CliRunner

from shapec.cli.main import app
from shapec.errors import ShapecError
from shapec.experiments.aggregate import aggregate
from shapec.experiments.presets import load_preset, preset_names
from shapec.experiments.report import write_report
from shapec.experiments.spec import expand
from shapec.experiments.spec_file import parse_spec
from shapec.experiments.sweep import run_sweep

TESTS = Path(__file__).resolve().parent
ROOT = TESTS.parent

TOY = """
name = "{name}"
organisms = ["tshape", "snake"]
robots = [10, 20, 0]
seeds = 4
[[algorithms]]
name = "toy"
runner = "sweep_fns:toy"
[[placements]]
start = "random"
[[placements]]
start = "lines"
[report]
kind = "{kind}"
"""


@pytest.fixture(autouse=True)
def _workers_import_tests(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv(
        "PYTHONPATH", os.pathsep.join([str(TESTS), os.environ.get("PYTHONPATH", "")])
    )


def toy_sweep(root: Path, name: str, kind: str) -> Path:
    spec = parse_spec(TOY.format(name=name, kind=kind), ROOT / "spec.toml")
    run_sweep(spec, root / name, workers=0)
    return root / name


def is_png(path: Path) -> bool:
    return path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and path.stat().st_size > 2000


def test_every_preset_loads_and_expands() -> None:
    expected = {"dam-robots", "dam-starts", "dam-seed-position", "astar-heuristics",
                "astar-robots", "compare"}  # fmt: skip
    assert expected <= set(preset_names())
    sizes = {name: len(expand(load_preset(name))) for name in expected}
    assert sizes["dam-robots"] == 5 * 6 * 40  # five shapes, 10..30 and Five, 40 seeds
    assert sizes["dam-starts"] == 5 * 2 * 40
    assert sizes["dam-seed-position"] == 4 * 40
    assert sizes["astar-heuristics"] == 10 * 2
    assert sizes["astar-robots"] == 5 * 8 * 2 * 2
    assert sizes["compare"] == 5 * 3 * 2 * 10


def test_aggregate_means_over_completed_runs() -> None:
    rows = [
        {"key": "a", "organism": "x", "status": "ok", "completed": True, "t": 10.0},
        {"key": "b", "organism": "x", "status": "ok", "completed": True, "t": 30.0},
        {"key": "c", "organism": "x", "status": "ok", "completed": False, "t": 400.0},
        {"key": "d", "organism": "x", "status": "crashed", "completed": None, "t": None},
        {"key": "e", "organism": "y", "status": "ok", "completed": True, "t": 5.0},
    ]
    x, y = aggregate(rows, ["organism"], ["t"])
    assert x.key == ("x",) and x.runs == 4 and x.completed == 2
    assert x.completion_rate == 0.5 and x.statuses == {"ok": 3, "crashed": 1}
    assert (x.metrics["t"].mean, x.metrics["t"].min, x.metrics["t"].max) == (20.0, 10.0, 30.0)
    assert y.metrics["t"].n == 1
    (over_ok,) = aggregate(rows[:4], ["organism"], ["t"], over="ok")
    assert over_ok.metrics["t"].max == 400.0


def test_dam_tables_put_the_thesis_numbers_beside_ours_and_draw_figures(tmp_path: Path) -> None:
    toy_sweep(tmp_path, "robots", "dam-robots")
    toy_sweep(tmp_path, "starts", "dam-starts")
    toy_sweep(tmp_path, "cmp", "compare")
    report = write_report(tmp_path)
    text = report.read_text()
    assert text.count("\n## ") == 3
    assert "| tshape | 10 |" in text and "| snake | Five |" in text  # dam-robots rows
    assert "| tshape | 70 |" in text  # Table 3.2: the thesis' best Tshape time
    assert "| tshape | 146 |" in text and "| 156 |" in text  # Table 3.3 beside ours
    figures = sorted((tmp_path / "figures").glob("*.png"))
    names = {f.name for f in figures}
    assert {"robots-distance.png", "robots-time.png", "robots-redundant.png",
            "starts-time.png", "cmp-time.png", "cmp-distance.png"} <= names  # fmt: skip
    assert all(is_png(f) for f in figures)
    assert "![formation time [s]](figures/robots-time.png)" in text
    # Writing again replaces the report (it is derived data) without error.
    assert write_report(tmp_path) == report


def test_report_of_a_real_astar_heuristics_sweep_via_the_cli(tmp_path: Path) -> None:
    out = tmp_path / "h"
    runner = CliRunner()
    res = runner.invoke(app, [
        "sweep", "--preset", "astar-heuristics", "--out", str(out), "--workers", "0", "--quiet",
        "--algo", "astar:planner=joint,heuristic=manhattan|assignment,timeout=2,arena=16",
        "--run-timeout", "10",
    ])  # fmt: skip
    assert res.exit_code == 0, res.output
    text = (out / "report.md").read_text()
    assert "| manhattan | 0.09 |" in text  # the thesis' Table 3.5 entry beside ours
    assert "| assignment | – |" in text  # ours only: the thesis had no assignment heuristic
    res = runner.invoke(app, ["report", str(out / "results.csv"), "--out", str(tmp_path / "r")])
    assert res.exit_code == 0, res.output
    assert (tmp_path / "r" / "report.md").read_text().startswith("# shapec sweep report")


def test_report_errors_are_clear(tmp_path: Path) -> None:
    with pytest.raises(ShapecError, match=r"no results\.csv"):
        write_report(tmp_path)
    res = CliRunner().invoke(app, ["report", str(tmp_path / "nope")])
    assert res.exit_code != 0


@pytest.mark.parametrize(
    ("files", "message"),
    [
        ({"results.csv": b"key,a\n\xd0\xff\n"}, r"not a shapec results table \(not UTF-8 text\)"),
        ({"results.csv": b"key,options\nk1,{bad\n"}, r"results\.csv:2: a JSON field"),
        ({"results.csv": b"key,a\nk1,1\n", "sweep.json": b"{bad"}, "not a sweep description"),
    ],
)
def test_unreadable_tables_are_errors_not_tracebacks(
    tmp_path: Path, files: dict[str, bytes], message: str
) -> None:
    for name, data in files.items():
        (tmp_path / name).write_bytes(data)
    with pytest.raises(ShapecError, match=message):
        write_report(tmp_path)


def test_report_says_what_ran_and_what_cells_mean_with_an_html_twin(tmp_path: Path) -> None:
    """Issue 28: the true seed count (not the preset's 40), counts as whole numbers, the cell
    format explained, and report.html with every figure inline."""
    spec = parse_spec(TOY.format(name="starts", kind="dam-starts").replace(
        'name = "starts"', 'name = "starts"\ndescription = "10 robots, 40 seeds (Table 3.3)"'),
        ROOT / "spec.toml")  # fmt: skip
    run_sweep(spec, tmp_path / "starts", workers=0)
    toy_sweep(tmp_path, "robots", "dam-robots")
    text = write_report(tmp_path).read_text()
    assert "40 seeds" not in text and "10 robots, 4 seeds (Table 3.3)" in text
    assert "4 seeds (0–3)" in text and '"m (a–b)" is the mean' in text
    redundant = [line.split("|")[6].strip() for line in text.splitlines()
                 if line.startswith("| tshape | 10 |")]  # fmt: skip
    low, high = redundant[0].split("(")[1].rstrip(")").split("–")
    assert low.isdigit() and high.isdigit()  # a count's range without decimals
    html = (tmp_path / "report.html").read_text()
    figures = list((tmp_path / "figures").glob("*.png"))
    assert html.startswith("<!DOCTYPE html>") and "<table>" in html
    assert html.count('src="data:image/png;base64,') == len(figures) == 4


def test_labels_with_numbers_sort_as_numbers() -> None:
    rows = [{"key": str(i), "algo_label": label, "status": "ok", "completed": True}
            for i, label in enumerate(("15 slipping", "3 locked", "1 locked", "6 locked",
                                       "5 slipping"))]  # fmt: skip
    order = [g.key[0] for g in aggregate(rows, ["algo_label"], [])]
    assert order == ["1 locked", "3 locked", "5 slipping", "6 locked", "15 slipping"]
