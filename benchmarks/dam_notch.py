"""One recruit docking into a tight place, many times: a fast, repeatable measure of the physics.

A tiny organism stands docked in the middle of an empty arena; one free robot starts at a random
pose 4-8 sizes from it and docks into one cell with the DAM recruit's own approach (the se2
planner, then the straight drive in), exactly as in a DAM run but with nothing else moving.
Layouts (the docking cell N is north of the recruiter P at the origin):

* ``open``: P alone; N has free cells on both sides.
* ``notch``: P and the cells beside N, (-1, 1) and (1, 1), docked (with (-1, 0) and (1, 0)):
  N is a slot exactly one robot wide.
* ``lane``: N at the end of a lane flush along a docked column: P and the column (1, 0..6)
  docked; no cell of the lane x = 0 below y = 7 can turn (its east neighbour is docked), so the
  robot drives the last 6 cells straight down, flush with the column.
* ``channel``: the same with a docked column on both sides: a channel one cell wide, 6 deep.

For each layout it prints the share of runs in which the robot reported itself in place (the
docking units would lock: within the latch's tolerance of the dock pose), the mean time to
there, and why the others failed.

    python benchmarks/dam_notch.py [--runs 40] [--first-seed 0] [--layouts open notch lane]
        [--param N=V]   (e.g. --param body=1.04: the former body, 1 + its 0.02 skin each side)
"""

from __future__ import annotations

import argparse
import math
import statistics
from collections import Counter

import numpy as np

from shapec.formers.dam.config import DamConfig, apply_params
from shapec.formers.dam.geometry import side_geometry
from shapec.formers.dam.messages import Beacon
from shapec.formers.dam.recruit import RecruitBrain, approach_planner
from shapec.sim.world import World

ARENA = 24.0
CENTRE = ARENA / 2
LAYOUTS: dict[str, list[tuple[int, int]]] = {
    "open": [(0, 0)],
    "notch": [(0, 0), (-1, 0), (1, 0), (-1, 1), (1, 1)],
    "lane": [(0, 0)] + [(1, y) for y in range(7)],
    "channel": [(0, 0)] + [(x, y) for x in (-1, 1) for y in range(7)],
}
POSITION_TOLERANCE = 0.15  # the latch's (shapec.formers.dam.docking)
ANGLE_TOLERANCE_DEG = 8.0


def one(layout: str, seed: int, cfg: DamConfig) -> tuple[str, float]:
    """Run one docking; (outcome, seconds): "docked", or the recruit's failure reason."""
    rng = np.random.default_rng(seed)
    world = World(ARENA, ARENA, dt=cfg.dt, max_speed=cfg.max_speed, max_turn=cfg.max_turn,
                  body=cfg.body)  # fmt: skip
    cells = LAYOUTS[layout]
    for cx, cy in cells:
        i = world.add_robot(CENTRE + cx, CENTRE + cy, math.pi / 2)
        world.dock(i, CENTRE + cx, CENTRE + cy, math.pi / 2)
    occupied = {(CENTRE + cx, CENTRE + cy) for cx, cy in cells}
    while True:
        r = rng.uniform(4.0, 8.0)
        a = rng.uniform(-math.pi, math.pi)
        x, y = CENTRE + r * math.cos(a), CENTRE + r * math.sin(a)
        if min(math.hypot(x - ox, y - oy) for ox, oy in occupied) > 2.0:
            break
    robot = world.add_robot(x, y, rng.uniform(-math.pi, math.pi))
    face, normal, goal, dock = side_geometry(CENTRE, CENTRE, 0, 0, cfg.approach_gap)
    beacon = Beacon(0, 0, face, normal, goal, dock, (0, 1), 2, tuple(sorted(occupied)))
    planner = approach_planner(cfg, ARENA, ARENA, seed, [])
    brain = RecruitBrain(robot, beacon, cfg, 0.0, planner)
    substeps = round(cfg.control_period / cfg.dt)
    bumped = False
    no_robots = np.zeros((0, 2))
    t = 0.0
    for tick in range(int(cfg.approach_timeout / cfg.control_period) + 2):
        t = round(tick * cfg.control_period, 9)
        pose = tuple(float(p) for p in world.poses()[robot])
        normals = world.bump_normals()[robot]
        bearing = math.atan2(normals[1], normals[0]) - pose[2]
        step = brain.tick(t, pose, bumped, lambda _r: no_robots, bump_bearing=bearing)  # type: ignore[arg-type]
        if step.outcome == "fail":
            return step.reason, t
        if step.outcome == "ready":
            px, py, pphi = world.poses()[robot]
            err = math.hypot(px - dock[0], py - dock[1])
            ang = abs((pphi - dock[2] + math.pi) % (2 * math.pi) - math.pi)
            if err <= POSITION_TOLERANCE and ang <= math.radians(ANGLE_TOLERANCE_DEG):
                return "docked", t
            return "ready off the pose", t
        v = np.zeros(world.n)
        w = np.zeros(world.n)
        v[robot], w[robot] = step.v, step.w
        world.set_velocity(v, w)
        for _ in range(substeps):
            world.step()
        bumped = bool(world.bumped()[robot])
    return "approach timed out", t


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--runs", type=int, default=40)
    ap.add_argument("--first-seed", type=int, default=0)
    ap.add_argument("--layouts", nargs="+", default=list(LAYOUTS), choices=list(LAYOUTS))
    ap.add_argument("--param", action="append", default=[], metavar="N=V")
    args = ap.parse_args()
    cfg = apply_params(DamConfig(), args.param) if args.param else DamConfig()
    seeds = range(args.first_seed, args.first_seed + args.runs)
    print(f"{'layout':8} {'docked':>8} {'mean s':>7}  failures")
    for layout in args.layouts:
        results = [one(layout, s, cfg) for s in seeds]
        ok = [t for why, t in results if why == "docked"]
        fails = Counter(why for why, _ in results if why != "docked")
        mean = f"{statistics.mean(ok):7.1f}" if ok else "      -"
        print(f"{layout:8} {len(ok):>3}/{len(results):<4} {mean}  "
              + ", ".join(f"{k}: {v}" for k, v in fails.most_common()))  # fmt: skip


if __name__ == "__main__":
    main()
