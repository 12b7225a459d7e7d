"""Every A* planner honours its deadline: ``solve`` (plan, validator, statistics) returns
within 10 % + 0.2 s of the time it was given, on problems it cannot finish that fast (joint A*
on the 42-robot lizard, scalable on the 1,148-robot gear, LaCAM and PIBT on the shipped
random-32-32-10 scenario). Wall-clock bounds: the promise itself, 10 % + 0.2 s."""

from __future__ import annotations

import dataclasses
import functools
import time
from pathlib import Path

import numpy as np
import pytest

from shapec.compiler.load import compile_file
from shapec.formers.astar.former import FORMER, solve
from shapec.formers.astar.options import AstarOptions
from shapec.formers.astar.problem import GridProblem
from shapec.formers.base import FormTask
from shapec.maps import read_map, read_scen

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"
ORGANISM = {"joint": "lizard", "scalable": "gear"}


@functools.cache
def _problem(planner: str) -> GridProblem:
    if planner in ORGANISM:
        org = compile_file(EXAMPLES / f"{ORGANISM[planner]}.org")
        task = FormTask(org, None, robots=None, seed=0)
        return FORMER.prepare(task, AstarOptions(planner=planner), np.random.default_rng(0)).grid
    grid = read_map(EXAMPLES / "random-32-32-10.map")
    entries = read_scen(EXAMPLES / "random-32-32-10-random-1.scen")
    starts, goals = tuple(e.start for e in entries), tuple(e.goal for e in entries)
    return GridProblem(grid, starts, goals, labelled=True)


@pytest.mark.parametrize("seconds", [0.001, 0.3, 3.0])
@pytest.mark.parametrize("planner", ["joint", "scalable", "lacam", "pibt"])
def test_planners_return_by_their_deadline(planner: str, seconds: float) -> None:
    problem = _problem(planner)
    options = dataclasses.replace(AstarOptions(planner=planner), timeout=seconds)
    start = time.perf_counter()
    result, _, _ = solve(problem, options, start + seconds, np.random.default_rng(0))
    took = time.perf_counter() - start
    assert took <= 1.1 * seconds + 0.2, (
        f"{planner} took {took:.2f} s for a {seconds} s deadline ({result.status.value})"
    )
    if seconds < 0.01:  # too short for any of these problems: the planner must stop
        assert result.status.value == "TIMEOUT", result.status
