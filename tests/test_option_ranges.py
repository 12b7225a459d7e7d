"""Option ranges, checked in one place (``shapec.ranges``) for every command: counts, seeds,
durations with inf, nan and huge values give one-line option errors, never a traceback."""

from __future__ import annotations

import math
from pathlib import Path

import pytest
from bounded import run_bounded

from shapec import ranges
from shapec.errors import OptionError

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"
DATA = Path(__file__).parent / "data"
CROSS = str(EXAMPLES / "cross.org")
PLAN = ["plan", "--map", str(DATA / "astar-8x6.map"), "--scen", str(DATA / "astar-8x6.scen")]
PLAN += ["-k", "2"]


@pytest.mark.parametrize(
    ("args", "option"),
    [
        (["form", CROSS, "--robots", "99999999999"], "--robots"),
        (["form", CROSS, "--robots", "-3"], "--robots"),
        (["form", CROSS, "--algo", "astar", "--robots", "0"], "--robots"),
        (["form", CROSS, "--timeout", "inf"], "--timeout"),
        (["form", CROSS, "--timeout", "nan"], "--timeout"),
        (["form", CROSS, "--timeout", "1e300"], "--timeout"),
        (["form", CROSS, "--algo", "astar", "--timeout", "nan"], "--timeout"),
        (["form", CROSS, "--seed", "-1"], "--seed"),
        (["form", CROSS, "--seed", "99999999999999999999999"], "--seed"),
        (["form", CROSS, "--no-record", "--record", "r.rrd"], "--record"),
        ([*PLAN, "--timeout", "nan"], "--timeout"),
        (["sweep", "--organism", CROSS, "--algo", "dam", "--workers", "99999"], "--workers"),
        (["sweep", "--organism", CROSS, "--algo", "dam", "--run-timeout", "inf"], "--run-timeout"),
    ],
)
def test_out_of_range_options_are_one_line_errors(
    tmp_path: Path, args: list[str], option: str
) -> None:
    res = run_bounded(args, timeout=60, cwd=tmp_path)
    assert res.returncode == 2 and "Traceback" not in res.stderr, res.stderr
    assert res.stderr.splitlines() == [res.stderr.strip()], res.stderr
    assert res.stderr.startswith(f"error: {option}: "), res.stderr
    assert not list(tmp_path.iterdir())  # nothing written


def test_astar_planning_may_take_no_limit() -> None:
    assert ranges.seconds("--timeout", math.inf, allow_inf=True) == math.inf
    with pytest.raises(OptionError, match="at most 10,000,000 seconds"):
        ranges.seconds("--timeout", math.inf)


def test_the_largest_swarm_is_rule_five_of_the_largest_organism() -> None:
    from shapec.lattice import MAX_MODULES

    assert ranges.MAX_ROBOTS == 5 * MAX_MODULES


def test_validators_convert_and_refuse() -> None:
    assert ranges.robots("--robots", 0) == 0 and ranges.seed("--seed", 2**63 - 1) == 2**63 - 1
    assert ranges.seconds("t", "2.5") == 2.5
    for bad in (True, "x", 1.5, None):
        with pytest.raises(OptionError):
            ranges.count("n", bad)
    seeds = ranges.seed_range("--seeds", 10, 10**12)
    assert len(seeds) == 10**12 and seeds[5] == 15
    assert tuple(ranges.seed_list("--seeds", [3, 1, 3])) == (3, 1)
    with pytest.raises(OptionError, match="at most 100,000"):
        ranges.runs("--seeds", 10**6)
