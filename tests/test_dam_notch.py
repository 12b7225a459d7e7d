"""A recruit docks into a one-cell notch and at the end of a flush lane, in the physics.

One free robot, the real se2 planner and recruit controller, the pymunk world with docked
modules: the docking cell's two side neighbours docked (a slot one robot wide), or its
approach reachable only straight along a docked column. ``benchmarks/dam_notch.py`` runs the
same over many seeds."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from shapec.formers.dam.config import DamConfig
from shapec.formers.dam.geometry import side_geometry
from shapec.formers.dam.messages import Beacon
from shapec.formers.dam.recruit import RecruitBrain, approach_planner
from shapec.sim.world import World

NOTCH = [(0, 0), (-1, 0), (1, 0), (-1, 1), (1, 1)]
LANE = [(0, 0)] + [(1, y) for y in range(7)]


def dock_once(cells: list[tuple[int, int]], start: tuple[float, float, float], cfg: DamConfig):
    """Drive one recruit from ``start`` (relative to the recruiter at the arena centre) into
    the cell north of it; returns (outcome, seconds, final pose error)."""
    c = 12.0
    world = World(24.0, 24.0, dt=cfg.dt, max_speed=cfg.max_speed, max_turn=cfg.max_turn,
                  body=cfg.body)  # fmt: skip
    for x, y in cells:
        i = world.add_robot(c + x, c + y, math.pi / 2)
        world.dock(i, c + x, c + y, math.pi / 2)
    robot = world.add_robot(c + start[0], c + start[1], start[2])
    face, normal, goal, dock = side_geometry(c, c, 0, 0, cfg.approach_gap)
    organism = tuple((c + x, c + y) for x, y in cells)
    beacon = Beacon(0, 0, face, normal, goal, dock, (0, 1), 2, organism)
    brain = RecruitBrain(robot, beacon, cfg, 0.0, approach_planner(cfg, 24.0, 24.0, 0, []))
    bumped, t = False, 0.0
    for tick in range(round(cfg.approach_timeout / cfg.control_period) + 1):
        t = round(tick * cfg.control_period, 9)
        x, y, phi = (float(p) for p in world.poses()[robot])
        nx, ny = world.bump_normals()[robot]
        step = brain.tick(t, (x, y, phi), bumped, lambda r: np.zeros((0, 2)),
                          bump_bearing=math.atan2(ny, nx) - phi)  # fmt: skip
        if step.outcome is not None:
            return step.outcome, t, math.hypot(x - dock[0], y - dock[1])
        v, w = np.zeros(world.n), np.zeros(world.n)
        v[robot], w[robot] = step.v, step.w
        world.set_velocity(v, w)
        for _ in range(round(cfg.control_period / cfg.dt)):
            world.step()
        bumped = bool(world.bumped()[robot])
    return "timeout", t, math.inf


STARTS = [(5.0, 4.0, 2.0), (-6.0, 3.0, -0.5), (2.0, 7.0, math.pi)]


@pytest.mark.parametrize("start", STARTS)
def test_a_recruit_docks_into_a_notch(start) -> None:
    outcome, t, err = dock_once(NOTCH, start, DamConfig())
    assert outcome == "ready" and err <= DamConfig().dock_tolerance and t < 30.0


@pytest.mark.parametrize("start", STARTS)
def test_a_recruit_docks_at_the_end_of_a_flush_lane(start) -> None:
    outcome, t, err = dock_once(LANE, start, DamConfig())
    assert outcome == "ready" and err <= DamConfig().dock_tolerance and t < 40.0


def test_the_former_wider_body_jams_in_the_notch() -> None:
    # 1.04 wide (a unit square plus its 0.02 skin on each side) meets both neighbours.
    outcome, _, _ = dock_once(NOTCH, STARTS[0], dataclasses.replace(DamConfig(), body=1.04))
    assert outcome != "ready"
