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
from shapec.formers.dam.fit import MAP_BYTES, check_fit, run_bytes, start_capacity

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
