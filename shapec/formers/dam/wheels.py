"""The robots' wheels: the controllers' commands into the world, and what failed wheels do.

``Wheels`` hands the commanded forward speeds and turn rates to the world unchanged; nothing can
strand a run. ``FaultyWheels`` decorates them with the fault injector's wheel hook: wheels lock
at their drawn times (a robot locked while free has failed for good), locked wheels stop and
slipping ones slow; and it tells when the failed robots make the organism unfinishable (too few
working robots left, or a failed robot standing on a missing goal cell or its approach).
"""

from __future__ import annotations

import numpy as np

from shapec.compiler.ir import Organism
from shapec.formers.dam.arena import Arena
from shapec.formers.dam.config import DamConfig
from shapec.formers.dam.docking import docked_cells
from shapec.formers.dam.faults import Faults
from shapec.sim.world import World
from shapec.trace import Event


class Wheels:
    """Reliable wheels."""

    def __init__(self, world: World) -> None:
        self.world = world

    def update(self, t: float) -> list[Event]:
        """Wheel faults that start at ``t``, as events."""
        return []

    def drive(self, v: np.ndarray, w: np.ndarray) -> None:
        self.world.set_velocity(v, w)

    def stranded(self) -> str:
        """Why the run cannot finish any more ("" while it can)."""
        return ""


class FaultyWheels(Wheels):
    """Wheels that lock and slip as the fault injector drew."""

    def __init__(
        self, world: World, faults: Faults, org: Organism, cfg: DamConfig, arena: Arena
    ) -> None:
        super().__init__(world)
        self.faults, self.org, self.cfg, self.arena = faults, org, cfg, arena

    def update(self, t: float) -> list[Event]:
        out = []
        for robot, free in self.faults.update_wheels(t, self.world.docked()):
            where = "" if free else " (docked: no effect)"
            out.append(Event(t, "wheels_locked", f"robot {robot}: wheels locked{where}", robot,
                             "WARN"))  # fmt: skip
        return out

    def drive(self, v: np.ndarray, w: np.ndarray) -> None:
        self.world.set_velocity(*self.faults.wheels(v, w))

    def stranded(self) -> str:
        if not self.faults.locked.any():
            return ""
        docked = self.world.docked()
        failed = self.faults.failed & ~docked
        working = int(np.count_nonzero(~docked & ~failed))
        have = int(np.count_nonzero(docked))
        need = len(self.org)
        if have + working < need:
            return (
                f"{int(failed.sum())} robots' wheels locked: {have} docked and {working} working "
                f"free robots cannot fill {need} modules"
            )
        if not failed.any():
            return ""
        poses = self.world.poses()
        filled = set(docked_cells(self.world, self.arena))
        sx, sy, _ = self.arena.seed_pose
        ids = np.flatnonzero(failed)
        fx, fy = poses[ids, 0] - sx, poses[ids, 1] - sy
        for m in self.org.modules:
            if m.cell in filled:
                continue
            # The cell itself, and the approach goal in front of it (the recruit drives in
            # from there along the parent-to-cell direction).
            spots = [(m.cell, "the goal cell")]
            if m.parent is not None:
                px, py = self.org.modules[m.parent].cell
                gap = 1.0 + self.cfg.approach_gap
                dx, dy = m.cell[0] - px, m.cell[1] - py
                spots.append(((px + gap * dx, py + gap * dy), "the approach to the goal cell"))
            for (cx, cy), what in spots:
                d = np.hypot(fx - cx, fy - cy)
                if d.min() < 0.8:
                    robot = int(ids[int(np.argmin(d))])
                    return f"robot {robot}'s wheels locked on {what} {m.cell}"
        return ""
