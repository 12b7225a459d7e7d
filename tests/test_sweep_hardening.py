"""Sweeps that never lose their metadata: the folder's lock before any file, options checked
before any run, a non-zero exit when a run crashed, workers that die with their parent, and
seed lists described rather than written out."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from bounded import run_bounded

from shapec.errors import ShapecError
from shapec.experiments.spec_file import load_spec
from shapec.experiments.sweep import SPEC_NAME, folder_lock, run_sweep

TESTS = Path(__file__).resolve().parent
EXAMPLES = TESTS.parent / "examples"
CLI = [sys.executable, "-c", "from shapec.cli.main import run; run()"]

SPEC = """
name = "toy"
organisms = ["a.org"]
seeds = {seeds}

[[algorithms]]
name = "toy"
runner = "sweep_fns:toy"
options = {{ {options} }}
"""


@pytest.fixture
def spec_dir(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    (tmp_path / "a.org").write_text("organism A\n")
    path = os.pathsep.join(filter(None, [str(TESTS), os.environ.get("PYTHONPATH", "")]))
    monkeypatch.setenv("PYTHONPATH", path)
    monkeypatch.syspath_prepend(str(TESTS))
    return tmp_path


def write_spec(folder: Path, options: str = "", seeds: int = 3) -> Path:
    path = folder / "toy.toml"
    path.write_text(SPEC.format(options=options, seeds=seeds))
    return path


def test_a_sweep_refused_by_the_lock_touches_no_file(spec_dir: Path) -> None:
    out = spec_dir / "out"
    first = load_spec(write_spec(spec_dir, seeds=2))
    run_sweep(first, out, workers=0)
    before = {p.name: p.read_bytes() for p in out.iterdir()}
    other = load_spec(write_spec(spec_dir, "sleep = 0.01", seeds=5))  # a different spec
    with folder_lock(out), pytest.raises(ShapecError, match="another sweep"):
        run_sweep(other, out, workers=0)
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before
    # Once the lock is free, the other spec is still refused: a folder holds one experiment.
    with pytest.raises(ShapecError, match=rf"{out} holds another sweep \(they differ in"):
        run_sweep(other, out, workers=0)
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before


def test_the_lock_is_held_for_the_whole_sweep(spec_dir: Path) -> None:
    out = spec_dir / "out"
    cmd = [*CLI, "sweep", str(write_spec(spec_dir, "sleep = 0.3", seeds=20)), "--out", str(out),
           "--workers", "0", "--quiet", "--no-report"]  # fmt: skip
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        deadline = time.monotonic() + 60
        while not (out / "results.csv").is_file() and time.monotonic() < deadline:
            time.sleep(0.05)
        spec = (out / SPEC_NAME).read_bytes()
        second = subprocess.run(
            [*CLI, "sweep", str(write_spec(spec_dir, seeds=4)), "--out", str(out), "--quiet"],
            capture_output=True, text=True, timeout=60,
        )  # fmt: skip
        assert second.returncode != 0 and "another sweep" in second.stderr
        assert (out / SPEC_NAME).read_bytes() == spec
    finally:
        proc.kill()
        proc.wait()


@pytest.mark.parametrize(
    ("flags", "words"),
    [
        (["--algo", "dam:timeout=abc"], "timeout: expected a number, got 'abc'"),
        (["--algo", "dam:params=flock_speed=abc"], "flock_speed expects a number"),
        (["--algo", "dam", "--start", "bogus"], "'bogus'"),
        (["--algo", "astar", "--start", "bogus"], "unknown value 'bogus'"),
        (["--algo", "dam:timeout=inf"], "timeout: 0 (by the organism) or a time limit"),
    ],
)
def test_bad_run_options_fail_the_dry_run_and_nothing_runs(
    tmp_path: Path, flags: list[str], words: str
) -> None:
    out = tmp_path / "out"
    base = ["sweep", "--organism", str(EXAMPLES / "cross.org"), "--seeds", "2", "--out", str(out)]
    for extra in (["--dry-run"], ["--workers", "0", "--quiet"]):
        res = run_bounded([*base, *flags, *extra], timeout=60)
        assert res.returncode == 2 and "Traceback" not in res.stderr, res.stderr
        assert len(res.stderr.splitlines()) == 1 and words in res.stderr, res.stderr
        assert "nothing was run" in res.stderr
        assert not out.exists()


def test_a_crashed_run_makes_the_sweep_exit_non_zero(spec_dir: Path) -> None:
    out = spec_dir / "out"
    cmd = [*CLI, "sweep", str(write_spec(spec_dir, "crash_seed = 1")), "--out", str(out),
           "--workers", "0", "--quiet", "--no-report"]  # fmt: skip
    res = subprocess.run(cmd, capture_output=True, text=True, timeout=60)
    assert res.returncode == 1 and "1 run crashed" in res.stderr, res.stderr
    assert len((out / "results.csv").read_text().splitlines()) == 4  # every row kept
    clean = [*CLI, "sweep", str(write_spec(spec_dir)), "--out", str(spec_dir / "ok"),
             "--workers", "0", "--quiet", "--no-report"]  # fmt: skip
    assert subprocess.run(clean, capture_output=True, timeout=60).returncode == 0


def test_workers_and_the_resource_tracker_die_with_a_killed_sweep(spec_dir: Path) -> None:
    psutil = pytest.importorskip("psutil")
    out = spec_dir / "out"
    cmd = [*CLI, "sweep", str(write_spec(spec_dir, "hang_seed = 0, sleep = 60", seeds=4)),
           "--out", str(out), "--workers", "2", "--quiet", "--no-report"]  # fmt: skip
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    main = psutil.Process(proc.pid)
    deadline = time.monotonic() + 90
    children: list = []
    while time.monotonic() < deadline:
        children = main.children(recursive=True)
        if len(children) >= 3:  # two workers and the resource tracker
            break
        time.sleep(0.1)
    assert len(children) >= 3, children
    time.sleep(1.0)  # the workers are past their start-up
    children = main.children(recursive=True)
    os.kill(proc.pid, signal.SIGKILL)  # the main process only, as a crash or an OOM kill would
    proc.wait()
    _, alive = psutil.wait_procs(children, timeout=15)
    for p in alive:
        p.kill()
    assert not alive, [p.cmdline() for p in alive]


@pytest.mark.parametrize("seeds", ["99999999999", "100000000", "0:99999999999"])
def test_a_huge_seed_list_is_refused_without_being_written_out(tmp_path: Path, seeds: str) -> None:
    cross = str(EXAMPLES / "cross.org")
    res = run_bounded(["sweep", "--organism", cross, "--algo", "dam", "--dry-run", "--seeds",
                       seeds, "--out", str(tmp_path / "o")], timeout=60)  # fmt: skip
    assert res.returncode == 2 and len(res.stderr.splitlines()) == 1, res.stderr
    assert "a sweep makes at most 100,000" in res.stderr
    assert res.cpu_seconds < 10 and res.peak_bytes < 1 << 30


def test_a_long_seed_range_is_described_not_listed(spec_dir: Path) -> None:
    spec = load_spec(write_spec(spec_dir, seeds=100_000))
    assert len(spec.seeds) == 100_000 and spec.seeds.listed is None
    assert spec.to_json()["seeds"] == {"start": 0, "count": 100_000}
    assert list(load_spec(write_spec(spec_dir, seeds=3)).seeds) == [0, 1, 2]
