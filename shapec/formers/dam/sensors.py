"""Each robot's sensor frame, read from the world: what a DAM controller is allowed to see.

``Sensors`` turns the world's poses, contacts and docking units into one ``SensorFrame`` per
tick with the models of ``shapec.sim.sensing`` (the proximity, wall and bump readings in one
compiled pass, ``sensing.frame_readings``): the nearest free robot within the reaction
distance, the nearest passive surface (arena wall or obstacle), the nearest docked module (a
module is a robot: it answers the proximity sensor with its own IR, which a passive surface
does not, so a robot tells the two apart locally), the bump sensor and the range sensor (every
robot in range, and which of them are docked modules, told apart the same way).
``FaultySensors`` decorates it with the fault injector's sensor hook: the wheel encoders report
locked wheels, and with noise the proximity readings, the range sensor and the beacon receiver
are noisy.
"""

from __future__ import annotations

import numpy as np

from shapec.formers.dam.config import DamConfig
from shapec.formers.dam.controller import SensorFrame
from shapec.formers.dam.faults import Faults
from shapec.sim import sensing
from shapec.sim.world import World


class Sensors:
    """The robots' sensors: ``frame(...)`` is this tick's readings of every robot."""

    def __init__(self, cfg: DamConfig, world: World) -> None:
        self.cfg, self.world = cfg, world
        self._modules = sensing.ModuleGrid()
        if world.n > sensing.PAIRWISE_MAX:  # numba and the compiled frame, while set up
            sensing.load_frame_kernels()
        # map_knowledge=sensed: the range sensor reports the static obstacles within reach.
        sensed = cfg.map_knowledge == "sensed" and cfg.approach != "pcontrol"
        self._edges = (
            sensing.polygon_edge_table(world.obstacles) if sensed and world.obstacles else None
        )

    def frame(
        self,
        poses: np.ndarray,
        bumped: np.ndarray,
        locked: np.ndarray,
        near: sensing.Neighbourhood | None = None,
    ) -> SensorFrame:
        """The readings at ``poses``; ``bumped``: the last tick's bumps, ``locked``: (N, 4) the
        docking units locked to a neighbour; ``near``: the tick's indexes over the robots, if
        they are shared."""
        world = self.world
        docked = world.docked()
        if near is None:
            near = sensing.Neighbourhood(poses[:, :2])
        near_d, near_b, org_d, org_b, wall_d, wall_b, bump_b = sensing.frame_readings(
            poses, self.cfg.reaction_distance, docked, (world.width, world.height),
            world.bump_normals(), self._modules,
        )  # fmt: skip
        if world.obstacles:
            od, ob = sensing.obstacle_distance(poses, world.obstacles)
            closer = od < wall_d
            wall_d, wall_b = np.where(closer, od, wall_d), np.where(closer, ob, wall_b)
        ranges = sensing.RangeSensor(poses[:, :2], near, docked)
        seen = None
        if self._edges is not None:
            seen = sensing.polygons_within(poses, self._edges, self.cfg.sense_range)
        return SensorFrame(
            pose=poses, near_dist=near_d, near_bearing=near_b, wall_dist=wall_d,
            wall_bearing=wall_b, module_dist=org_d, module_bearing=org_b,
            bumped=bumped.copy(), bump_bearing=bump_b,
            locked=locked.copy(), scan=ranges.scan, modules=ranges.modules,
            obstacles_seen=seen,
        )  # fmt: skip


class FaultySensors(Sensors):
    """The sensors through the fault injector: wheel encoders; noisy proximity, range sensor
    and beacon receiver."""

    def __init__(self, inner: Sensors, faults: Faults) -> None:
        self.inner, self.faults = inner, faults

    def frame(
        self,
        poses: np.ndarray,
        bumped: np.ndarray,
        locked: np.ndarray,
        near: sensing.Neighbourhood | None = None,
    ) -> SensorFrame:
        frame = self.inner.frame(poses, bumped, locked, near)
        f = self.faults
        frame.wheels_locked = f.failed.copy()
        if not f.spec.noisy:
            return frame
        frame.near_dist, frame.near_bearing = f.proximity(frame.near_dist, frame.near_bearing)
        frame.wall_dist, frame.wall_bearing = f.proximity(frame.wall_dist, frame.wall_bearing)
        frame.module_dist, frame.module_bearing = f.proximity(
            frame.module_dist, frame.module_bearing, modules=True
        )
        frame.scan = f.scan(frame.scan, poses)
        if frame.modules is not None:
            frame.modules = f.scan(frame.modules, poses, modules=True)
        frame.beacon_view = f.beacon_view(poses)
        return frame
