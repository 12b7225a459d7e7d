"""The compiled world step (``shapec.sim.step_kernels``) and its worker thread
(``shapec.sim.overlap``) move every robot to the bit as the numpy step does: single worlds,
golden DAM runs forced compiled, and a DAM run with lone robots both ways."""

from __future__ import annotations

import json
import math
from typing import Any

import numpy as np
import pytest
from test_dam_golden import GOLDEN
from test_dam_golden import _run as golden_run

from shapec.sim import world
from shapec.sim.overlap import Overlap
from shapec.sim.world import World


def _swarm(compiled: bool, overlap: bool, lone: bool) -> World:
    """A crowd on a jittered grid with an obstacle, some robots packed into contact."""
    side = 40.0
    square = np.array([(18.0, 18.0), (22.0, 18.0), (22.0, 22.0), (18.0, 22.0)])
    w = World(side, side, obstacles=[square], lone=lone, compiled=compiled, overlap=overlap)
    rng = np.random.default_rng(3)
    g = 16
    poses = [(1.5 + 2.3 * (k % g) + rng.uniform(-0.2, 0.2), 1.5 + 2.3 * (k // g),
              float(rng.uniform(-math.pi, math.pi))) for k in range(g * g)]  # fmt: skip
    poses = [p for p in poses if not (16.5 < p[0] < 23.5 and 16.5 < p[1] < 23.5)]
    w.add_robots(poses)
    return w


def _run(w: World, steps: int) -> list[np.ndarray]:
    rng = np.random.default_rng(5)
    for s in range(steps):
        if s % 10 == 0:
            v1, v2 = rng.uniform(-0.3, 1.4, w.n), rng.uniform(-0.3, 1.4, w.n)
        if s % 2 == 0:  # a controller's period of two steps: the lone check runs ahead
            w.set_wheels(v1, v2)
        if s == 40:
            w.dock(7, *w.poses()[7])
        if s == 90:
            w.undock(7)
        w.step()
    return [w.poses(), w.velocities(), w.distance_travelled(), np.array([w.max_overlap()]),
            w.contacts(), w._inside.copy()]  # fmt: skip


@pytest.mark.parametrize("lone", [True, False])
def test_the_compiled_step_and_its_overlap_are_the_numpy_step_bit_for_bit(lone: bool) -> None:
    numpy_run = _run(_swarm(compiled=False, overlap=False, lone=lone), 160)
    for overlap in (False, True):
        compiled_run = _run(_swarm(compiled=True, overlap=overlap, lone=lone), 160)
        for a, b in zip(numpy_run, compiled_run, strict=True):
            assert np.array_equal(a, b)
    # Some robots were outside the space (the coast ran) and some inside, touching.
    assert not numpy_run[-1].all() if lone else numpy_run[-1].all()
    assert len(numpy_run[4]) > 0


def test_the_worker_runs_jobs_in_order_and_raises_a_jobs_error_at_its_join() -> None:
    worker = Overlap()
    seen: list[int] = []
    failing = worker.start(lambda: 1 / 0)
    jobs = [worker.start(seen.append, k) for k in range(5)]
    with pytest.raises(ZeroDivisionError):
        failing.join()
    for job in jobs:
        assert job.join() is None
    assert seen == list(range(5))
    worker.close()


def _summary(name: str, form_dam: Any) -> dict[str, Any]:
    return json.loads(json.dumps(golden_run(name, form_dam)))


@pytest.mark.parametrize(
    "name", ["cross-s0", pytest.param("cross-obstacles", marks=pytest.mark.slow)]
)
def test_golden_runs_are_the_same_with_the_compiled_step(
    name: str, form_dam: Any, monkeypatch: pytest.MonkeyPatch
) -> None:
    # The golden swarms are below KERNEL_MIN: forced compiled, they must not move a bit.
    monkeypatch.setattr(world, "KERNEL_MIN", 0)
    assert _summary(name, form_dam) == json.loads(GOLDEN.read_text())[name]


def test_a_run_with_lone_robots_is_the_same_compiled_with_the_overlap_or_in_numpy(
    form_dam: Any, monkeypatch: pytest.MonkeyPatch
) -> None:
    # Lone robots out of the space from the first robot on: the coast and the lone check
    # run in the worker thread in one run, in numpy on the main thread in the other.
    monkeypatch.setattr(world, "LONE_MIN", 0)
    monkeypatch.setattr(world, "KERNEL_MIN", 0)
    compiled = _summary("hshape-s1", form_dam)
    monkeypatch.setattr(world, "KERNEL_MIN", 10**9)
    monkeypatch.setattr(world, "OVERLAP", False)
    assert _summary("hshape-s1", form_dam) == compiled
