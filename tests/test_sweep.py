"""Sweep machinery: specs and keys, the results table, crashes and timeouts, resume, backends.

The runs here use the tiny seeded run function in ``tests/sweep_fns.py`` so the machinery is
tested in seconds; the formers' own adapters are tested in ``test_sweep_formers.py``.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest
import sweep_fns

from shapec.errors import ShapecError, SourceError
from shapec.experiments.spec import expand
from shapec.experiments.spec_file import load_spec, parse_spec
from shapec.experiments.spec_flags import AxisFlags, apply_flags
from shapec.experiments.sweep import SweepInterrupted, run_sweep
from shapec.experiments.table import ResultsTable, read_rows, table_columns
from shapec.experiments.timeout import RunTimeout, time_limit

TESTS = Path(__file__).resolve().parent

SPEC = """
name = "toy"
organisms = ["a.org", "b.org"]
robots = [10, 20]
seeds = 3
run_timeout = 5

[[algorithms]]
name = "toy"
runner = "sweep_fns:toy"
options = {{ {options} }}
"""


def det(rows: list[dict]) -> list[dict]:
    """Rows without wall-clock columns, sorted by key: what must match across backends."""
    return sorted(
        ({k: v for k, v in r.items() if not k.startswith("wall_")} for r in rows),
        key=lambda r: r["key"],
    )


@pytest.fixture
def spec_dir(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    (tmp_path / "a.org").write_text("organism A\n")
    (tmp_path / "b.org").write_text("organism B\n")
    # Spawned workers (local pool, Dask) must import sweep_fns too.
    monkeypatch.setenv(
        "PYTHONPATH", os.pathsep.join([str(TESTS), os.environ.get("PYTHONPATH", "")])
    )
    return tmp_path


def write_spec(spec_dir: Path, options: str = "") -> Path:
    path = spec_dir / "spec.toml"
    path.write_text(SPEC.format(options=options))
    return path


# ---------------------------------------------------------------- specs


def test_expansion_is_deterministic_and_keys_are_stable(spec_dir: Path) -> None:
    spec = load_spec(write_spec(spec_dir))
    runs = expand(spec)
    assert len(runs) == 2 * 2 * 3
    assert [r.key for r in runs] == [r.key for r in expand(load_spec(write_spec(spec_dir)))]
    assert len({r.key for r in runs}) == len(runs)
    # Seeds innermost, then algorithms/placements, robots, organisms outermost.
    assert [(r.organism, r.robots, r.seed) for r in runs[:4]] == [
        ("a.org", 10, 0), ("a.org", 10, 1), ("a.org", 10, 2), ("a.org", 20, 0)
    ]  # fmt: skip
    # The key ignores paths and wall limits: the same sweep elsewhere names runs the same.
    moved = parse_spec(
        write_spec(spec_dir).read_text().replace("run_timeout = 5", ""), spec_dir / "x.toml"
    )
    assert [r.key for r in expand(moved)] == [r.key for r in runs]


def test_vary_and_placements_expand_as_products(spec_dir: Path) -> None:
    text = """
organisms = ["a.org"]
seeds = [7]
[[algorithms]]
name = "astar"
options = { planner = "joint" }
vary = { heuristic = ["euclid", "manhattan", "dijkstra"] }
[[placements]]
start = "vertical"
[[placements]]
start = "horizontal"
"""
    runs = expand(parse_spec(text, spec_dir / "s.toml"))
    assert len(runs) == 6
    assert {r.params()["heuristic"] for r in runs} == {"euclid", "manhattan", "dijkstra"}
    assert {r.params()["start"] for r in runs} == {"vertical", "horizontal"}
    assert all(r.params()["planner"] == "joint" for r in runs)


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ('organisms = ["a.org"]\n[[algorithms]]\nname = "nope"', "unknown algorithm 'nope'"),
        ('organisms = ["a.org"]\n[[algorithms]]\nname = "dam"\noptions = {colour = 1}', "colour"),
        ('organisms = ["zz.org"]\n[[algorithms]]\nname = "dam"', "organism 'zz.org' not found"),
        ('organisms = ["a.org"]', "algorithms: missing"),
        ('organisms = ["a.org"]\nrobotz = 3\n[[algorithms]]\nname = "dam"', "robotz: unknown key"),
        ('organisms = ["a.org"]\nseeds = "x"\n[[algorithms]]\nname = "dam"', "seeds"),
        ('organisms = ["a.org"]\nseeds = [-1]\n[[algorithms]]\nname = "dam"', "not be negative"),
        ('organisms = ["a.org"]\nrun_timeout = nan\n[[algorithms]]\nname = "dam"', "run_timeout"),
        (
            'organisms = ["a.org"]\n[[algorithms]]\nname = "dam"\n[[placements]]\nstrat = "lines"',
            "placements[0].strat: unknown key",
        ),
    ],
)
def test_bad_specs_name_the_file_and_key(spec_dir: Path, text: str, message: str) -> None:
    with pytest.raises(ShapecError) as info:
        parse_spec(text, spec_dir / "bad.toml")
    assert message in str(info.value)
    assert "bad.toml" in str(info.value)


def test_a_spec_that_is_not_text_is_an_error(spec_dir: Path) -> None:
    (spec_dir / "bin.toml").write_bytes(b'name = "\xd0\xff"\n')
    with pytest.raises(ShapecError, match=r"bin.toml:1:9: error: not UTF-8 text"):
        load_spec(spec_dir / "bin.toml")


def test_toml_syntax_error_points_at_line_and_column(spec_dir: Path) -> None:
    with pytest.raises(SourceError) as info:
        parse_spec('name = "x"\norganisms = [\n  "a.org" "b.org"]\n', spec_dir / "bad.toml")
    rendered = info.value.render()
    assert rendered.startswith(str(spec_dir / "bad.toml") + ":3:")
    assert "^" in rendered
    # An error at the end of the document points just past its last character.
    with pytest.raises(SourceError) as info:
        parse_spec('name = "x"\nseeds = [1', spec_dir / "bad.toml")
    assert info.value.render().startswith(f"{spec_dir / 'bad.toml'}:2:11: error: Unclosed array")


def test_flags_replace_axes_of_a_spec(spec_dir: Path) -> None:
    spec = load_spec(write_spec(spec_dir))
    flags = AxisFlags(robots="10:30:10", seeds="5", placement={"start": "random,lines"})
    merged = apply_flags(spec, flags, spec_dir)
    assert merged.robots == (10, 20, 30)
    assert tuple(merged.seeds) == (0, 1, 2, 3, 4)
    assert merged.placements == ((("start", "random"),), (("start", "lines"),))
    assert merged.organisms == spec.organisms
    with pytest.raises(ShapecError, match="--organism"):
        apply_flags(None, AxisFlags(algos=["dam"]), spec_dir)
    built = apply_flags(
        None, AxisFlags(organisms=["a.org"], algos=["astar:heuristic=euclid|manhattan"]), spec_dir
    )
    assert [a.options for a in built.algorithms] == [
        (("heuristic", "euclid"),), (("heuristic", "manhattan"),)
    ]  # fmt: skip


# ---------------------------------------------------------------- timeouts


def test_time_limit_in_main_thread_and_in_a_worker_thread() -> None:
    def spin() -> None:
        while True:
            time.sleep(0.005)

    t0 = time.perf_counter()
    with pytest.raises(RunTimeout), time_limit(0.2):
        spin()
    assert time.perf_counter() - t0 < 2
    caught: list[BaseException] = []

    def in_thread() -> None:
        try:
            with time_limit(0.2):
                spin()
        except RunTimeout as err:
            caught.append(err)

    th = threading.Thread(target=in_thread)
    th.start()
    th.join(5)
    assert not th.is_alive() and len(caught) == 1
    with time_limit(1.0):  # a block that ends in time raises nothing, later either
        pass
    time.sleep(0.05)


# ---------------------------------------------------------------- running


def test_crashes_and_timeouts_are_rows_and_do_not_stop_the_others(spec_dir: Path) -> None:
    spec = load_spec(write_spec(spec_dir, "crash_seed = 1, hang_seed = 2"))
    spec = apply_flags(spec, AxisFlags(run_timeout=0.5), spec_dir)
    summary = run_sweep(spec, spec_dir / "out", workers=0)
    rows = read_rows(summary.table)
    assert len(rows) == 12 and summary.counts == {"ok": 4, "crashed": 4, "timeout": 4}
    by_seed = {r["seed"]: r for r in rows if r["robots"] == 10 and r["organism"] == "a.org"}
    assert by_seed[1]["status"] == "crashed"
    assert by_seed[1]["error"].startswith("ValueError: toy crash on seed 1 | second line")
    assert by_seed[2]["status"] == "timeout" and "0.5 s wall limit" in by_seed[2]["error"]
    assert by_seed[0]["status"] == "ok" and by_seed[0]["result"] in ("formed", "timeout")
    assert isinstance(by_seed[0]["sim_time_s"], float)
    # The table file has one physical line per row (header + 12).
    assert len(summary.table.read_text().splitlines()) == 13


def test_a_file_in_place_of_the_sweep_folder_is_an_error(spec_dir: Path) -> None:
    spec = load_spec(write_spec(spec_dir))
    (spec_dir / "taken").write_text("kept")
    with pytest.raises(ShapecError, match=r"cannot make the sweep folder .* is not a folder"):
        run_sweep(spec, spec_dir / "taken", workers=0)
    (spec_dir / "out").mkdir()
    (spec_dir / "out" / "recordings").write_text("kept")
    with pytest.raises(ShapecError, match="cannot make the recordings folder"):
        run_sweep(spec, spec_dir / "out", workers=0, record=True)
    assert (spec_dir / "taken").read_text() == "kept"
    # A results.csv that is not a table is refused before its cut last line is "repaired".
    (spec_dir / "other").mkdir()
    (spec_dir / "other" / "results.csv").write_text("name,value\nunfinished")
    with pytest.raises(ShapecError, match="not a shapec results table"):
        run_sweep(spec, spec_dir / "other", workers=0)
    assert (spec_dir / "other" / "results.csv").read_text() == "name,value\nunfinished"


def test_local_processes_give_the_same_rows_as_inline_and_survive_a_dying_worker(
    spec_dir: Path,
) -> None:
    spec = load_spec(write_spec(spec_dir, "die_seed = 2, crash_seed = 1"))
    # die_seed kills its process (inline it would kill pytest): compare on a safe sweep.
    safe = load_spec(write_spec(spec_dir, "crash_seed = 1"))
    a = read_rows(run_sweep(safe, spec_dir / "a", workers=0).table)
    b = read_rows(run_sweep(safe, spec_dir / "b", workers=2).table)
    assert det(a) == det(b)
    dying = read_rows(run_sweep(spec, spec_dir / "c", workers=2).table)
    assert len(dying) == 12 and len({r["key"] for r in dying}) == 12
    died = [r for r in dying if r["seed"] == 2]
    assert {r["status"] for r in died} == {"crashed"}
    assert all("worker process died" in r["error"] for r in died)
    assert {r["status"] for r in dying if r["seed"] == 0} == {"ok"}


def test_rerun_skips_done_runs_and_retry_failed_redoes_failures(spec_dir: Path) -> None:
    spec = load_spec(write_spec(spec_dir, "crash_seed = 1"))
    out = spec_dir / "out"
    first = run_sweep(spec, out, workers=0)
    assert first.written == 12
    again = run_sweep(spec, out, workers=0)
    assert again.skipped == 12 and again.written == 0
    retry = run_sweep(spec, out, workers=0, retry_failed=True)
    assert retry.written == 4 and set(retry.counts) == {"crashed"}
    assert len(read_rows(out / "results.csv")) == 12  # the last row per key wins


def test_an_interrupted_sweep_loses_nothing_and_resumes(
    spec_dir: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    spec = load_spec(write_spec(spec_dir))
    clean = read_rows(run_sweep(spec, spec_dir / "clean", workers=0).table)
    out = spec_dir / "out"
    monkeypatch.setattr(sweep_fns, "INTERRUPT_AT_SEED", 2)  # third run of the first group
    with pytest.raises(SweepInterrupted, match="2 new rows"):
        run_sweep(spec, out, workers=0)
    assert len(read_rows(out / "results.csv")) == 2
    monkeypatch.setattr(sweep_fns, "INTERRUPT_AT_SEED", None)
    resumed = run_sweep(spec, out, workers=0)
    assert resumed.skipped == 2 and resumed.written == 10
    rows = read_rows(out / "results.csv")
    assert len(out.joinpath("results.csv").read_text().splitlines()) == 13  # no duplicates
    assert det(rows) == det(clean)


def test_a_killed_sweep_process_resumes_without_loss_or_duplicates(spec_dir: Path) -> None:
    spec = write_spec(spec_dir, "sleep = 0.15")
    out = spec_dir / "out"
    cli = [sys.executable, "-c", "from shapec.cli.main import run; run()"]
    cmd = [*cli, "sweep", str(spec), "--out", str(out), "--workers", "1", "--quiet", "--no-report"]
    proc = subprocess.Popen(cmd, start_new_session=True, stdout=subprocess.DEVNULL,
                            stderr=subprocess.PIPE)  # fmt: skip
    table = out / "results.csv"
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline:
        if table.is_file() and len(table.read_text().splitlines()) >= 1 + 4:
            break
        time.sleep(0.05)
    os.killpg(proc.pid, signal.SIGKILL)  # the whole group: the sweep and its worker
    proc.wait()
    partial = read_rows(table)
    assert 4 <= len(partial) < 12
    # A write cut in the middle leaves a partial last line: simulate the worst case too.
    with table.open("a") as fh:
        fh.write("a-org-toy-r20-s2-half,a.org,,20")
    done = subprocess.run(cmd, capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    rows = read_rows(table)
    lines = table.read_text().splitlines()
    assert len(lines) == 13 and len({r["key"] for r in rows}) == 12
    assert {r["key"] for r in partial} <= {r["key"] for r in rows}
    clean = read_rows(run_sweep(load_spec(spec), spec_dir / "clean", workers=0).table)
    assert det(rows) == det(clean)


def test_recordings_are_off_by_default_and_one_file_per_run_with_record(spec_dir: Path) -> None:
    spec = load_spec(write_spec(spec_dir))
    rows = read_rows(run_sweep(spec, spec_dir / "plain", workers=0).table)
    assert all(r["recording"] is None for r in rows)
    assert not (spec_dir / "plain" / "recordings").exists()
    rows = read_rows(run_sweep(spec, spec_dir / "rec", workers=0, record=True).table)
    paths = [spec_dir / "rec" / r["recording"] for r in rows]
    assert len(set(paths)) == 12 and all(p.is_file() for p in paths)
    assert all(r["recording"].startswith("recordings/") for r in rows)  # relative to the table


def test_the_table_is_locked_against_a_second_writer(tmp_path: Path) -> None:
    path = tmp_path / "results.csv"
    with ResultsTable.open(path, table_columns([])), pytest.raises(ShapecError, match="another"):
        ResultsTable.open(path, table_columns([]))


def test_dask_local_cluster_gives_the_same_rows_as_local_processes(spec_dir: Path) -> None:
    distributed = pytest.importorskip("distributed")
    spec = load_spec(write_spec(spec_dir, "crash_seed = 1, hang_seed = 2"))
    spec = apply_flags(spec, AxisFlags(run_timeout=0.5), spec_dir)
    local = read_rows(run_sweep(spec, spec_dir / "local", workers=2).table)
    with distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None
    ) as cluster:
        remote = read_rows(
            run_sweep(spec, spec_dir / "dask", cluster=cluster.scheduler_address).table
        )
    assert det(remote) == det(local)
    assert {r["status"] for r in remote} == {"ok", "crashed", "timeout"}


def test_cli_sweep_from_flags_and_dry_run(spec_dir: Path) -> None:
    from typer.testing import CliRunner

    from shapec.cli.main import app

    spec = write_spec(spec_dir)
    out = spec_dir / "out"
    runner = CliRunner()
    res = runner.invoke(app, ["sweep", str(spec), "--out", str(out), "--dry-run", "--seeds", "2"])
    assert res.exit_code == 0, res.output
    assert "8 runs, 0 done" in res.output
    res = runner.invoke(
        app, ["sweep", str(spec), "--out", str(out), "--workers", "0", "--quiet", "--no-report"]
    )
    assert res.exit_code == 0, res.output
    assert "12 runs, 0 already done" in res.output
    res = runner.invoke(app, ["sweep", str(spec), "--workers", "-1"])
    assert res.exit_code != 0
