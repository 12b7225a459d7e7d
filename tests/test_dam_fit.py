"""The up-front fit rule: swarms whose start poses or run do not fit are refused before the run,
with the reason and the largest swarm that fits."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from shapec.cli.main import app
from shapec.compiler.load import compile_file
from shapec.errors import InfeasibleError, OptionError, ShapecError
from shapec.formers.dam.arena import Arena, line_starts, random_starts, swarm_size
from shapec.formers.dam.config import DamConfig
from shapec.formers.dam.fit import (
    MAP_BYTES,
    RECORD_BYTES,
    ROBOT_BYTES,
    TRACE_BYTES,
    check_fit,
    run_bytes,
    start_capacity,
)

EXAMPLES = Path(__file__).resolve().parent.parent / "examples"


def test_a_crowded_arena_is_refused_with_the_largest_swarm_that_fits() -> None:
    snake = compile_file(EXAMPLES / "snake.org")
    cfg = DamConfig(robots=5000, arena_width=50, arena_height=50)
    with pytest.raises(OptionError) as err:
        check_fit(snake, cfg, available=None)
    text = str(err.value)
    assert "--robots" in text and "50 x 50 arena" in text and "at most 441 robots fit" in text
    check_fit(snake, DamConfig(robots=441, arena_width=50, arena_height=50), available=None)


def test_what_the_rule_accepts_the_sampler_places() -> None:
    """The rule's capacity is safely below where random sequential starts jam (and the lines
    it accepts stay inside the walls)."""
    cfg = DamConfig()
    arena = Arena(30.0, 30.0, (15.0, 15.0, 0.0), [])
    room = start_capacity(cfg, 30.0, 30.0, [(0, 0)], None)
    seed = np.array([[15.0, 15.0]])
    assert len(random_starts(arena, cfg, room, seed, np.random.default_rng(0))) == room
    with pytest.raises(InfeasibleError):  # jammed well before twice the rule's figure
        random_starts(arena, cfg, 2 * room, seed, np.random.default_rng(0))
    lines = DamConfig(start="lines")
    room = start_capacity(lines, 30.0, 30.0, [(0, 0)], None)
    poses = np.array(line_starts(arena, lines, room, np.zeros((0, 2))))
    assert len(poses) == room and poses[:, 0].min() >= 1.0 and poses[:, 0].max() <= 29.0


def test_a_run_that_would_exceed_memory_says_so() -> None:
    gear = compile_file(EXAMPLES / "gear.org")
    cfg = DamConfig(robots=20_000, timeout=600.0)
    need = run_bytes(cfg, 20_000, len(gear))
    with pytest.raises(OptionError) as err:
        check_fit(gear, cfg, available=need // 2)
    assert "GB of memory" in str(err.value) and "--timeout" in str(err.value)
    largest = int(str(err.value).split("at most ")[1].split()[0])
    assert run_bytes(cfg, largest, len(gear)) <= need // 2 < run_bytes(cfg, largest + 1, len(gear))
    check_fit(gear, cfg, available=need)


def test_the_cli_refuses_up_front(tmp_path: Path) -> None:
    res = CliRunner().invoke(app, [
        "form", str(EXAMPLES / "snake.org"), "--robots", "60", "--no-record", "--quiet",
        "--out", str(tmp_path), "--param", "arena_width=12", "--param", "arena_height=12",
    ])  # fmt: skip
    err = res.exception
    assert isinstance(err, ShapecError) and err.exit_code == 2  # the CLI's exit code 2
    assert "do not fit" in err.render() and "at most 10 robots fit" in err.render()
    assert not list(tmp_path.iterdir())  # refused before anything ran


def test_a_run_too_long_for_memory_names_the_longest_timeout_that_fits() -> None:
    """Not even the organism's own robots fit the time limit's trace: the message names the
    longest --timeout whose run fits (and one second more would not)."""
    import dataclasses

    gear = compile_file(EXAMPLES / "gear.org")
    cfg = DamConfig(timeout=3000.0)
    n = swarm_size(cfg, gear)
    available = run_bytes(dataclasses.replace(cfg, timeout=1000.0), n, len(gear)) + 5
    with pytest.raises(OptionError) as err:
        check_fit(gear, cfg, available=available)
    text = str(err.value)
    assert "no swarm of at least the 1148 robots" in text
    longest = float(text.split("a --timeout of at most ")[1].split()[0])
    assert longest == 1000.0
    check_fit(gear, dataclasses.replace(cfg, timeout=longest), available=available)
    with pytest.raises(OptionError):
        check_fit(gear, dataclasses.replace(cfg, timeout=longest + 1), available=available)


def test_the_estimate_counts_the_organism_maps() -> None:
    """The members' maps are linear in the modules (shared facts): a module more, a fixed
    number of bytes more, whatever the organism's size."""
    cfg = DamConfig(timeout=600.0)
    per_module = [run_bytes(cfg, 2000, m + 1) - run_bytes(cfg, 2000, m) for m in (10, 1000, 5000)]
    assert per_module[0] == per_module[1] == per_module[2] == MAP_BYTES > 0


def _between(cfg: DamConfig, robots: int, modules: int) -> int:
    """Memory that holds the run without its recording but not with it."""
    bare = run_bytes(cfg, robots, modules, record=False)
    recorded = run_bytes(cfg, robots, modules, record=True)
    assert bare + RECORD_BYTES * robots <= recorded  # the recording's columns are counted
    return (bare + recorded) // 2


def test_a_run_refused_for_its_recording_fits_without_it() -> None:
    """The memory rule counts the recording's columns only for a run that records: a memory
    between the two refuses the recorded run, names --no-record as a way out, and takes the
    same run without recording."""
    gear = compile_file(EXAMPLES / "gear.org")
    cfg = DamConfig(robots=6000, timeout=600.0)
    available = _between(cfg, 6000, len(gear))
    with pytest.raises(OptionError) as err:
        check_fit(gear, cfg, available=available, record=True)
    text = str(err.value)
    bare = run_bytes(cfg, 6000, len(gear), record=False)
    assert text.startswith("error: --robots: 6000 robots do not fit: a 600 s run needs about ")
    assert "GB of memory with its recording" in text and "a shorter --timeout needs less" in text
    assert f"with --no-record these 6000 fit (about {bare / 1e9:.1f} GB, no recording)" in text
    largest = int(text.split("at most ")[1].split()[0])  # fewer robots: the recorded run fits
    assert run_bytes(cfg, largest, len(gear)) <= available < run_bytes(cfg, largest + 1, len(gear))
    check_fit(gear, cfg, available=available, record=False)


def test_no_record_is_named_only_when_it_alone_fits() -> None:
    gear = compile_file(EXAMPLES / "gear.org")
    cfg = DamConfig(robots=6000, timeout=600.0)
    available = run_bytes(cfg, 6000, len(gear), record=False) - 1
    for record in (True, False):
        with pytest.raises(OptionError) as err:
            check_fit(gear, cfg, available=available, record=record)
        text = str(err.value)
        assert "--no-record" not in text and "at most " in text
        assert ("with its recording" in text) is record


def test_the_estimate_without_recording_counts_the_trace_alone() -> None:
    cfg = DamConfig(timeout=600.0)
    samples = 600 / cfg.sample_period + 2
    per_robot = [run_bytes(cfg, 1001, 50, record=r) - run_bytes(cfg, 1000, 50, record=r)
                 for r in (False, True)]  # fmt: skip
    assert per_robot == [ROBOT_BYTES + TRACE_BYTES * samples,
                         ROBOT_BYTES + (TRACE_BYTES + RECORD_BYTES) * samples]  # fmt: skip


def test_the_cli_refuses_a_recorded_run_and_starts_it_with_no_record(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    """``shapec form`` hands --no-record to the rule: with a memory (the rule's, not the
    machine's) between the two, the recorded run exits 2 with the message and no traceback,
    and the same run with --no-record starts (and times out at its 1 s limit: exit 1)."""
    from shapec.cli import main
    from shapec.formers.dam import fit

    snake = compile_file(EXAMPLES / "snake.org")
    memory = _between(DamConfig(timeout=1.0), 30, len(snake))
    monkeypatch.setattr(fit, "available_memory", lambda: memory)
    argv = ["shapec", "form", str(EXAMPLES / "snake.org"), "--timeout", "1", "--quiet",
            "--out", str(tmp_path)]  # fmt: skip
    monkeypatch.setattr("sys.argv", argv)
    with pytest.raises(SystemExit) as done:
        main.run()
    err = capsys.readouterr().err
    assert done.value.code == 2 and "Traceback" not in err
    assert err.startswith("error: --robots: 30 robots do not fit: a 1 s run needs about")
    assert "with its recording" in err and "with --no-record these 30 fit" in err
    assert not list(tmp_path.iterdir())  # refused before anything ran
    monkeypatch.setattr("sys.argv", [*argv, "--no-record"])
    with pytest.raises(SystemExit) as done:
        main.run()
    out = capsys.readouterr().out
    assert done.value.code == 1 and out.startswith("snake: timeout: 1 of 6 docked"), out
    assert [p.name for p in tmp_path.iterdir()] == ["snake-dam-s0"]


def test_a_sweep_checks_memory_as_it_records(tmp_path: Path, monkeypatch) -> None:
    """A sweep records only with --record: its up-front check counts the recording then."""
    from shapec.experiments.checks import check_runs
    from shapec.experiments.spec import expand
    from shapec.experiments.spec_file import SpecError, parse_spec
    from shapec.formers.dam import fit

    snake = compile_file(EXAMPLES / "snake.org")
    monkeypatch.setattr(fit, "available_memory", lambda: _between(DamConfig(), 30, len(snake)))
    text = """
organisms = [{ name = "snake" }]
seeds = [0]
[[algorithms]]
name = "dam"
options = { timeout = 400 }
"""
    runs = list(expand(parse_spec(text, tmp_path / "sweep.toml")))
    assert check_runs(runs) == 1  # not recorded: fits
    with pytest.raises(SpecError) as err:
        check_runs(runs, record=True)
    assert "with --no-record these 30 fit" in str(err.value)


def test_the_rule_counts_the_samples_the_harness_takes() -> None:
    """The trace samples at whole control ticks: a sample_period below the control period
    samples every tick, not more often, and the rule counts as many (at most two more)."""
    import math

    from shapec.formers.dam.fit import sample_period
    from shapec.formers.dam.harness import Harness

    snake = compile_file(EXAMPLES / "snake.org")
    for period in (0.05, 0.25):
        cfg = DamConfig(timeout=1.5, sample_period=period)
        taken = len(Harness(snake, cfg, 0).run().trace.times)
        counted = math.ceil(1.5 / sample_period(cfg)) + 2
        assert counted - 2 <= taken <= counted, (period, taken, counted)
    assert sample_period(DamConfig(sample_period=0.05)) == DamConfig().control_period
