"""DAM configuration: the defaults, --param overrides and their errors."""

from __future__ import annotations

import pytest

from shapec.errors import OptionError
from shapec.formers.dam.config import DamConfig, apply_params, parse_seed_at
from shapec.formers.dam.options import check_flag_conflicts


def test_defaults_follow_the_thesis_table():
    c = DamConfig()
    assert c.recruit_range == 7.0 and c.recruit_half_angle_deg == 90.0
    assert c.reaction_distance == 2.5 and c.recruit_wait == 3.0 and c.timeout_for(14) == 400.0
    assert c.gain_v == 0.5 and c.gain_w == 0.9 and c.flock_speed == 1.7
    assert c.recruit == "auto" and c.approach == "se2" and c.lock_avoidance == "id"
    assert c.recruit_for(7) == "sequential" and c.recruit_for(11) == "parallel"
    assert c.robots_for(7) == 35 and c.robots_for(1148) == 1448
    assert c.robots_for(7) == 35  # rule Five
    assert DamConfig(robots=12).robots_for(7) == 12


def test_params_are_typed():
    c = apply_params(DamConfig(), ["robots=20", "flock_speed=2.5", "recruit=parallel",
                                   "start=lines", "seed-at=left-top"])  # fmt: skip
    assert (c.robots, c.flock_speed, c.recruit, c.start, c.seed_at) == (
        20,
        2.5,
        "parallel",
        "lines",
        "left-top",
    )


@pytest.mark.parametrize(
    ("param", "words"),
    [
        ("nope=1", "unknown parameter 'nope'"),
        ("robots=many", "expects a whole number"),
        ("dt=x", "expects a number"),
        ("approach=teleport", "must be one of se2, ompl, pcontrol"),
        ("dt=-1", "dt must be more than 0 and at most 1 s, got -1"),
        ("robots=99999999999", "robots must be 0 to 500,000 robots, got 99,999,999,999"),
        ("robots=" + "9" * 5000, "a number of 5,000 digits"),
        ("robots=²", "expects a whole number"),
        ("timeout_per_module=1e308", "at most 10,000,000 s, got 1e+308"),
        ("arena_width=1e6", "arena_width must be 0 to 10,000 sizes"),
        ("flock_speed=inf", "must be finite"),
        ("sample_period=0.01", "sample_period (0.01) must be >= dt"),
        ("robots", "expected NAME=VALUE"),
        ("control_period=0.07", "whole multiple of dt"),
        ("seed_at=middle", "expected one of center"),
    ],
)
def test_bad_params_name_the_option(param, words):
    with pytest.raises(OptionError) as err:
        apply_params(DamConfig(), [param])
    assert words in str(err.value)
    assert str(err.value).startswith("error: --")


def test_a_param_given_twice_is_refused():
    with pytest.raises(OptionError, match="robots is given twice"):
        apply_params(DamConfig(), ["robots=3", "robots=4"])


def test_a_flag_and_its_param_together_are_refused():
    check_flag_conflicts(["robots=3"], {"approach"})  # different knobs: fine
    with pytest.raises(OptionError, match=r"robots=\.\.\. and --robots both set robots"):
        check_flag_conflicts(["robots=3"], {"robots"})


def test_a_huge_obstacle_field_is_refused_before_any_work():
    cfg = ["arena_width=1e4", "arena_height=1e4", "obstacle_density=0.1"]
    with pytest.raises(OptionError, match="25,000,000 cells"):
        apply_params(DamConfig(), cfg)


def test_seed_place_parsing():
    assert parse_seed_at("right-bottom") == "right-bottom"
    assert parse_seed_at("4.5,6") == (4.5, 6.0)
    with pytest.raises(OptionError):
        parse_seed_at("4,")
    for bad, words in (("nan,1", "must be finite"), ("1e308,2", "0 to 10,000 sizes")):
        with pytest.raises(OptionError, match=words):
            parse_seed_at(bad)
    with pytest.raises(OptionError, match=r"^error: --param: expected one of"):
        apply_params(DamConfig(), ["seed_at="])  # names the option it came from


def test_auto_arena_grows_with_the_swarm():
    c = DamConfig()
    assert c.arena_for(10) == (45.0, 45.0)  # calibrated (docs/dam.md)
    assert c.arena_for(35) == (45.0, 45.0)
    w, h = c.arena_for(400)  # 0.04 robots per unit area beyond the calibrated base
    assert w == pytest.approx(100.0) and h == pytest.approx(100.0)
    assert c.arena_for(40) == (45.0, 45.0)
    assert DamConfig(arena_width=12, arena_height=9).arena_for(500) == (12.0, 9.0)


def test_the_default_time_limit_grows_with_the_organism() -> None:
    c = DamConfig()
    assert c.timeout == 0.0  # auto
    assert [c.timeout_for(n) for n in (7, 100, 144, 1148)] == [400.0, 400.0, 576.0, 4592.0]
    assert DamConfig(timeout=250.0).timeout_for(1148) == 250.0
    assert DamConfig(timeout_per_module=2.0).timeout_for(1148) == 2296.0
    # ... and with its critical path: 12 s a docking on it (a 287-module spiral, 259 long)
    assert c.timeout_for(287) == 1148.0 and c.timeout_for(287, 259) == 3108.0
    assert c.timeout_for(1148, 48) == 4592.0 and c.timeout_for(7, 6) == 400.0


def test_the_run_limit_reads_the_critical_path_of_the_holds() -> None:
    """The harness' limit: the tree's depth and the holds' chains for parallel recruitment,
    every docking for the sequential token."""
    import dataclasses

    from shapec.compiler.load import compile_text
    from shapec.compiler.schedule import parallel_schedule
    from shapec.formers.dam.harness import time_limit
    from shapec.formers.dam.holds import critical_path, recruit_holds, to_runtime

    chain = compile_text("organism c\nseed { F: chain 40 }\n", "c.org")  # 41 modules
    par = DamConfig(recruit="parallel")
    assert critical_path(chain, {}) == 40
    assert time_limit(chain, par, {}) == 480.0
    assert time_limit(chain, dataclasses.replace(par, recruit="sequential"), {}) == 480.0
    from pathlib import Path

    from shapec.cli.import_ import imported_source

    word = Path(__file__).resolve().parents[1] / "benchmarks" / "data" / "word.txt"
    org = compile_text(imported_source(word.read_text(), word), "word.org")
    sched = parallel_schedule(org)
    holds = to_runtime(org, sched.holds)
    assert holds == recruit_holds(org, par)
    assert critical_path(org, holds) == sched.critical_path == 27  # holds lengthen it
    assert critical_path(org, {}) == sched.depth == 25
    paired = parallel_schedule(org, pairs=True)  # lane pairs count as if they bound
    holds = to_runtime(org, paired.holds, paired.lanes)
    assert holds == recruit_holds(org, dataclasses.replace(par, lane_pairs=True))
    assert critical_path(org, holds) >= 27


def test_every_parameter_is_listed_with_its_own_note() -> None:
    """``--list-params`` reads the field comments: a comment block above a field without a
    trailing comment is that field's, not a continuation of the field before."""
    from shapec.formers.dam.listing import fault_rows, param_rows

    notes = {name: note for name, _, note in param_rows()}
    assert all(notes.values()), [n for n, v in notes.items() if not v]
    assert notes["max_turn"] == "turn-rate limit [rad/s]"
    assert notes["body"].startswith("A robot's body")
    assert notes["timeout"].endswith("at least the thesis' 400 s")
    assert "fmt" not in " ".join(note for _, _, note in fault_rows())


def test_the_approach_limit_covers_a_drive_around_a_wide_organism() -> None:
    """A recruit invited on the far side of a wide organism has to go round it: the limit is
    ``approach_timeout`` or the time to drive once around the organism's box, if longer."""
    c = DamConfig()
    assert c.approach_timeout_for(4, 4) == 60.0  # the thesis' organisms: unchanged
    assert c.approach_timeout_for(55, 6) == 2 * 61 / 1.5  # a lettering: 81.3 s
    assert DamConfig(approach_timeout=100.0).approach_timeout_for(55, 6) == 100.0


def test_the_harness_runs_with_the_approach_limit_of_its_organism() -> None:
    from shapec.compiler.load import compile_text
    from shapec.formers.dam.harness import Harness

    wide = compile_text('organism wide "a line"\nseed { R: chain 60 }\n')  # 61 x 1 cells
    assert Harness(wide, DamConfig(), 0).cfg.approach_timeout == 2 * 62 / 1.5
