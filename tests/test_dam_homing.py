"""--param home_range (shapec.formers.dam.homing): free robots learn the organism's box from
their range sensor, beacons and neighbours, and turn back to it while lonely; off by default
and in sequential recruitment."""

from __future__ import annotations

import math

import numpy as np
import pytest

from shapec.formers.dam.config import DamConfig
from shapec.formers.dam.controller import SensorFrame, State, SwarmController
from shapec.formers.dam.geometry import side_geometry
from shapec.formers.dam.messages import Beacon, Kind, SwarmMessage
from shapec.formers.dam.streams import Streams

ON = DamConfig(approach="pcontrol", recruit="parallel", home_range=5.0)


def swarm(n: int, cfg: DamConfig = ON) -> SwarmController:
    return SwarmController(n, cfg, Streams(np.random.default_rng(1), n))


def frame(poses, module=None) -> SensorFrame:
    poses = np.asarray(poses, dtype=float)
    n = len(poses)
    md, mb = module if module is not None else (np.full(n, np.inf), np.zeros(n))
    return SensorFrame(
        pose=poses, near_dist=np.full(n, np.inf), near_bearing=np.zeros(n),
        wall_dist=np.full(n, 50.0), wall_bearing=np.zeros(n),
        module_dist=np.asarray(md, float), module_bearing=np.asarray(mb, float),
        bumped=np.zeros(n, bool), bump_bearing=np.zeros(n), locked=np.zeros((n, 4), bool),
        scan=lambda i, r: np.zeros((0, 2)),
    )  # fmt: skip


def test_off_by_default_and_in_sequential_recruitment():
    assert swarm(3, DamConfig(recruit="parallel")).home is None
    assert swarm(3, DamConfig(recruit="sequential", home_range=5.0)).home is None
    assert swarm(3).home is not None


def test_a_sensed_module_starts_the_box_and_a_far_lonely_robot_turns_back():
    ctrl = swarm(2)
    # robot 0 senses a module 2.5 ahead (surface; its centre 3 ahead), robot 1 nothing
    f = frame([[10, 10, 0], [60, 60, 0]], module=([2.5, math.inf], [0.0, 0.0]))
    ctrl.step(0.0, 0, f, {}, {})
    assert ctrl.home[0] == pytest.approx([13, 10, 13, 10])
    assert np.isnan(ctrl.home[1]).all()
    # robot 0 drove off to the west facing away: it turns back (slowly, nearly in place)
    ctrl.step(0.1, 1, frame([[0, 10, math.pi], [60, 60, 0]]), {}, {})
    act = ctrl.step(0.2, 2, frame([[0, 10, math.pi], [60, 60, 0]]), {}, {})
    assert ctrl.state[0] == State.FLOCKING
    assert abs(act.w[0]) == pytest.approx(ON.max_turn)
    assert act.v[0] < ON.flock_speed
    # within home_range of its box it flocks as before (the random turn, at flock_speed)
    act = ctrl.step(0.3, 3, frame([[9, 10, math.pi], [60, 60, 0]]), {}, {})
    assert abs(act.w[0]) <= ON.flock_turn + 1e-12
    assert act.v[0] == pytest.approx(ON.flock_speed)


def test_neighbours_share_their_boxes_within_comm_range_once_a_second():
    ctrl = swarm(3)
    ctrl.home[0] = [0, 0, 4, 4]
    ctrl.home[1] = [10, 0, 12, 2]
    # 0 and 1 are 8 apart (within comm_range 12), 2 is 40 away
    f = frame([[20, 20, 0], [28, 20, 0], [60, 20, 0]])
    ctrl.step(0.0, 0, f, {}, {})
    assert ctrl.home[0] == pytest.approx([0, 0, 12, 4])
    assert ctrl.home[1] == pytest.approx([0, 0, 12, 4])
    assert np.isnan(ctrl.home[2]).all()


def test_a_beacon_heard_replaces_the_box_with_the_organisms():
    ctrl = swarm(3)
    ctrl.home[1] = [-50, -50, 50, 50]  # modules since gone are forgotten
    face, normal, goal, dock = side_geometry(10.0, 10.0, 0, 1, 1.0)
    points = ((10.0, 10.0), (11.0, 10.0), (11.0, 12.0))
    b = Beacon(0, 1, face, normal, goal, dock, (1, 0), 3, points)
    msg = SwarmMessage(Kind.RECRUITMENT, 0, face, ON.recruit_range, recruiter=0, beacon=b)
    f = frame([[10, 10, 0], [14, 10, 0], [90, 90, 0]])
    ctrl.state[0] = State.IN_ORGANISM
    ctrl.step(0.05, 1, f, {1: [msg]}, {})
    assert ctrl.home[1] == pytest.approx([10, 10, 11, 12])


def test_a_crowded_robot_does_not_turn_back():
    n = 12  # eleven neighbours within sense_range: more than half the arena's density
    ctrl = swarm(n)
    poses = [[100 + 0.5 * k, 100, math.pi] for k in range(n)]
    ctrl.home[:] = [0, 0, 1, 1]
    act = ctrl.step(0.0, 0, frame(poses), {}, {})
    flocking = ctrl.state == State.FLOCKING
    assert flocking.any()
    assert np.all(np.abs(act.w[flocking]) <= ON.flock_turn + 1e-12)


def _block(side: int):
    from pathlib import Path

    from shapec.cli.import_ import imported_source
    from shapec.compiler.load import compile_text

    text = ("#" * side + "\n") * side
    return compile_text(imported_source(text, Path("block.txt")), "block.org")


def test_sequential_runs_are_the_same_with_it_on(example):
    from shapec.formers.dam.harness import run_dam

    org = example("cross")
    a = run_dam(org, DamConfig(), 0)
    b = run_dam(org, DamConfig(home_range=7.0), 0)
    assert (a.status, a.sim_time, a.final_cells) == (b.status, b.sim_time, b.final_cells)


def test_a_parallel_run_with_it_on_is_the_same_run_for_the_same_seed():
    from shapec.formers.dam.harness import Harness

    org = _block(4)  # 16 modules: parallel
    cfg = DamConfig(home_range=7.0, timeout=25.0)
    runs = []
    for _ in range(2):
        h = Harness(org, cfg, 3)
        r = h.run()
        runs.append((r.status, r.sim_time, r.final_cells, h.ctrl.home.tobytes()))
    assert runs[0] == runs[1]
    assert not np.isnan(np.frombuffer(runs[0][3])).all()  # some robots learned the organism
