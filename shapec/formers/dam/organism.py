"""The organism's members: who they are, how the first ones start (a seed with the plan or
sequence, or a source organism told what leaves), and each member's FSM state.

Every call into a member's brain (``ModuleBrain``) ends in ``_module_state``, which keeps the
set of busy members (recruitment sessions or leaving: the only ones a tick runs) and the FSM
state (Recruitment, InOrganism, Disassembly). ``Organism`` is that part of ``SwarmController``;
the members' messages and ticks are ``shapec.formers.dam.members``.
"""

from __future__ import annotations

import numpy as np

from shapec.formers.dam.brain import Effects, ModuleBrain
from shapec.formers.dam.config import DamConfig
from shapec.formers.dam.fsm import (
    DISASSEMBLY,
    IN_ORGANISM,
    RECRUITMENT,
    Actions,
    Leaver,
    SensorFrame,
    State,
)
from shapec.formers.dam.holds import Holds
from shapec.formers.dam.messages import BusKind, BusMessage
from shapec.formers.dam.recruit import RecruitBrain


class Organism:
    """The members' part of a ``SwarmController`` (the fields are its)."""

    cfg: DamConfig
    state: np.ndarray
    modules: dict[int, ModuleBrain]
    recruits: dict[int, RecruitBrain]
    leavers: dict[int, Leaver]
    early_bus: dict[int, list[BusMessage]]
    _busy: set[int]
    formed: bool
    organisms: int
    finished: set[int]
    no_units: set[int]
    fed: np.ndarray

    def _finish(self, seed: int) -> None:
        """The seed robot ``seed`` announced its organism complete."""
        self.finished.add(seed)
        self.formed = len(self.finished) >= self.organisms

    def watch_units(self, sensors: SensorFrame, t: float, act: Actions) -> None:
        """Self-repair, each member from its own sensors and map: a docking unit unlocked
        under a child that was not ordered to leave (the child is lost: report and refill),
        its own front unit unlocked (its parent is gone: leave with the subtree), and whether
        each repair session's cell and approach are clear (its range sensor)."""
        for i, brain in list(self.modules.items()):
            if i in self.leavers or brain.leaving:
                continue
            fx = Effects()
            if brain.parent is not None and not sensors.locked[i, 0]:
                brain.leave_for_repair("cut_off", fx)
            else:
                lost = [side for side in brain.children if not sensors.locked[i, side]
                        and brain.members.get(brain.child_cell(side), -1) != -1]  # fmt: skip
                for side in lost:
                    brain.unit_lost(side, t, fx)
                for sess in brain.sessions.values():
                    if sess.repair:
                        sess.blocked = _not_clear(brain, sess.side, sensors)
            if fx.bus or fx.events:
                self._apply(i, fx, act)
                self._module_state(brain)

    def drop(self, i: int, t: float, x: float, y: float, act: Actions) -> None:
        """Fault: member ``i`` lost its docking units; it drives off as a free robot."""
        brain = self.modules[i]
        brain.leaving = True
        self.no_units.add(i)  # it knows its units failed: it answers no beacon again
        self.leavers[i] = Leaver(brain.parent, t, x, y)
        self._module_state(brain)
        act.events.append((i, "dropped", f"module {brain.org_id} lost its docking units", "WARN"))

    def add_module(self, brain: ModuleBrain) -> None:
        self.modules[brain.robot] = brain
        self.fed[brain.robot] = False  # its map follows the bus's feed from its first frames
        self.state[brain.robot] = State.IN_ORGANISM
        self._mark_busy(brain)

    def seed_sequential(self, brain: ModuleBrain, plan: tuple[tuple[int, str], ...]) -> Effects:
        """The seed starts in Recruitment with the token and the whole plan."""
        self.add_module(brain)
        fx = Effects()
        brain.take_token(0, plan, 0.0, fx)
        self._module_state(brain)
        return fx

    def seed_parallel(
        self, brain: ModuleBrain, sequence: tuple[str, ...], holds: Holds | None = None
    ) -> Effects:
        """The seed starts in Recruitment with the whole symbol sequence and every hold."""
        self.add_module(brain)
        fx = Effects()
        brain.start_branch(sequence, 0.0, fx, holds)
        self._module_state(brain)
        return fx

    def seed_reconfigure(
        self, brain: ModuleBrain, leaving: frozenset[int], renumber: tuple[tuple[int, int], ...]
    ) -> Effects:
        """The seed of a pre-assembled organism orders the modules the target lacks to leave."""
        fx = Effects()
        brain.leave_pending = set(leaving)
        fx.bus.append(BusMessage(BusKind.LEAVE, brain.robot, None, leaving=leaving,
                                 renumber=renumber))  # fmt: skip
        brain.on_bus(BusMessage(BusKind.LEAVE, brain.robot, None, leaving=leaving,
                                renumber=renumber), 0.0, fx)  # fmt: skip
        fx.events.append(("disassembly", f"{len(leaving)} modules must leave", "INFO"))
        if not leaving:
            brain.start_growth(0.0, fx)
        self._module_state(brain)
        return fx

    def _mark_busy(self, brain: ModuleBrain) -> None:
        if brain.sessions or brain.leaving:
            self._busy.add(brain.robot)
        else:
            self._busy.discard(brain.robot)
            # An idle member sends no beacon: its organism points (as many as the organism
            # has modules) would otherwise stay with every member that ever called.
            brain._points = ()

    def recruiting_modules(self) -> list[ModuleBrain]:
        """The members with recruitment sessions, by robot id (they are all busy: only the
        busy members are looked at)."""
        modules = self.modules
        return [modules[i] for i in sorted(self._busy) if i in modules and modules[i].sessions]

    def _module_state(self, brain: ModuleBrain) -> None:
        # After every call into a member's brain: the states as plain ints (an Enum member
        # lookup costs a microsecond). The brain may have changed: a held member looks again
        # (read first: every attribute set on a brain goes through Membership.__setattr__).
        if brain.asleep:
            brain.asleep = False
        if brain.repeat is not None:
            brain.repeat = None
        self._mark_busy(brain)
        if brain.robot in self.leavers:
            self.state[brain.robot] = DISASSEMBLY
        else:
            self.state[brain.robot] = RECRUITMENT if brain.recruiting else IN_ORGANISM


#: A robot centre this close to a cell's centre occupies it (sizes).
_IN_CELL = 0.6


def _not_clear(brain: ModuleBrain, side: int, sensors: SensorFrame) -> bool:
    """Does the member's range sensor report a robot or module in the cell on its ``side``
    or in that cell's approach cell?"""
    x, y, _ = brain.pose
    points = sensors.scan(brain.robot, 2.0 + _IN_CELL)
    if not len(points):
        return False
    for cx, cy in (brain.child_cell(side), brain.approach_cell(side)):
        px, py = x + cx - brain.cell[0], y + cy - brain.cell[1]
        if bool(np.any(np.hypot(points[:, 0] - px, points[:, 1] - py) < _IN_CELL)):
            return True
    return False
