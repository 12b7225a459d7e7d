"""Self-repair: a module that lost its docking units leaves a vacancy the organism fills.

Only what a module senses and hears:

* **A lost child.** A parent whose docking unit on a side unlocks while the child there was
  not ordered to leave (its cell is not marked leaving, -1, in the organism map) knows the
  child is gone, and with it the child's subtree (cut off from the bus). From its own plan or
  branch (``shapec.formers.dam.subtrees``) it knows that subtree's cells: it tells the
  organism (VACANT with those cells: every member drops them from its map, the seed notes the
  vacancy) and opens a repair session for the child's cell whose new module is handed the
  subtree's plan part (sequential: a token with it; parallel: its branch and holds), as in
  growth. The session calls only once the cell and its approach cell are clear (its range
  sensor) and any blocking part it waits for is gone (its map).
* **A cut-off subtree.** A module whose own front unit unlocked (its parent dropped) is cut
  off from the seed's bus: it leaves, and tells its children over its own bus (CUT) to leave
  too; each leaves when its children have (Disassembly, leaves first, MSG-UnDocked).
* **A closed vacancy.** The seed, hearing the vacancy, checks on its map and its tree whether
  the lost part can be grown again (``shapec.formers.dam.closure``), and again whenever a
  module joins on the way in it found (growth goes on meanwhile); if the modules around it
  closed its approach it orders the blocking part off (DISMANTLE on the bus: the part's root
  leaves with its subtree, leaves first, each told by its parent over the bus). The blocking
  root's parent grows it again from its own plan once the root is gone, holding until the
  lost part is back; the vacancy's parent calls only once the root is off its map.

When the new modules join (JOINED on the bus, or the seed's own docking) the seed counts the
vacancy filled and how long it stood open, and ticks off the cells to be grown again; the run
is formed again when no seed has either left (``shapec.formers.dam.harness``). The robot that
dropped knows its units failed and answers no beacon again. ``Repair`` is that part of
``ModuleBrain``.
"""

from __future__ import annotations

from shapec.formers.dam.closure import decide
from shapec.formers.dam.geometry import direction_of
from shapec.formers.dam.holds import HoldEntry
from shapec.formers.dam.messages import BusKind, BusMessage
from shapec.formers.dam.session import HELD, UNENGAGED, Effects, Session
from shapec.formers.dam.subtrees import Part, Subtrees
from shapec.lattice import DIRECTIONS, SIDE_INDEX, Cell

#: A side letter for each side index (any letter of that index gives the same child pose).
_LETTER = {index: letter for letter, index in SIDE_INDEX.items() if letter != "M"}


class Repair(Subtrees):
    """The self-repair part of a ``ModuleBrain`` (the fields are the brain's; its subtrees
    come from ``Subtrees``)."""

    robot: int
    org_id: int
    cell: Cell
    heading: int
    children: dict[int, int]
    child_org: dict[int, int]
    members: dict[Cell, int]
    sessions: dict[int, Session]
    vacancies: dict[Cell, float]
    repairs: list[float]
    regrow: set[Cell]
    regrow_sides: dict[int, tuple[HoldEntry, ...]]
    leaving: bool
    leave_reason: str
    open_children: set[int]
    waiting_child: int | None
    parent: int | None  # None: the seed

    def child_cell(self, side: int) -> Cell:
        """The lattice cell of the module docked on own ``side``."""
        dx, dy = DIRECTIONS[direction_of(self.heading, side)]
        return self.cell[0] + dx, self.cell[1] + dy

    def approach_cell(self, side: int) -> Cell:
        """The cell a recruit for own ``side`` docks from (beyond the child's cell)."""
        dx, dy = DIRECTIONS[direction_of(self.heading, side)]
        return self.cell[0] + 2 * dx, self.cell[1] + 2 * dy

    # ------------------------------------------------------------------ a lost child
    def unit_lost(self, side: int, t: float, fx: Effects) -> None:
        """The unit on ``side`` unlocked with its child not leaving: report, recruit again."""
        robot = self.children.pop(side)
        self._forget_growth(robot)
        cell = self.child_cell(side)
        org = self.members.get(cell, -1)
        self.child_org.pop(org, None)
        part = self.part(side)
        lost = part.cells() if part is not None and part.root == org else ((cell, org),)
        for c, _ in lost:
            self.members.pop(c, None)
        fx.bus.append(BusMessage(BusKind.VACANT, self.robot, None, org_id=org, cell=cell,
                                 cells=lost))  # fmt: skip
        below = f" with {len(lost) - 1} below it" if len(lost) > 1 else ""
        fx.events.append(("vacancy", f"module {org} (robot {robot}) lost{below}: side "
                          f"{_LETTER[side]} recruits again", "WARN"))  # fmt: skip
        self._regrow_session(side, org, part if lost[0][1] == org else None, t, ())
        if self.parent is None:
            self._heard_vacancy(cell, lost, t, fx)

    def _regrow_session(
        self, side: int, org: int, part: Part | None, t: float, waits: tuple[HoldEntry, ...]
    ) -> None:
        """A repair session for own ``side``: its new module gets ``part``'s plan to grow."""
        sess = Session(side, _LETTER[side], org, since=t, repair=True, waits=waits)
        if part is not None:
            sess.letter, sess.branch, sess.size = part.letter, part.branch, part.size
            sess.plan_start, sess.plan = part.plan_start, part.plan
        self.sessions[side] = sess

    def on_vacant(self, msg: BusMessage, t: float, fx: Effects) -> None:
        """Another module reported a vacancy: forget its cells; the seed notes it."""
        if msg.cell is None:
            return
        lost = msg.cells or ((msg.cell, msg.org_id if msg.org_id is not None else -1),)
        for c, _ in lost:
            self.members.pop(c, None)
        if self.parent is None:
            self._heard_vacancy(msg.cell, lost, t, fx)

    def _heard_vacancy(
        self, cell: Cell, lost: tuple[tuple[Cell, int], ...], t: float, fx: Effects
    ) -> None:
        """The seed: note the vacancy and the cells to grow again, and look at its way in."""
        self.vacancies[cell] = t
        self.regrow.update(c for c, _ in lost)
        self.lost_parts[cell] = lost
        self._look(cell, t, fx)

    def _look(self, cell: Cell, t: float, fx: Effects) -> None:
        """The seed: can the part lost at ``cell`` (what of it is not back) be grown again?
        If the modules around it closed the way, order the blocking part off; if it is open,
        watch the way (a module docking on it makes the seed look again)."""
        self.watch.pop(cell, None)
        lost = tuple((c, o) for c, o in self.lost_parts[cell] if c in self.regrow)
        tree = self.tree()
        if not lost or any(o not in tree or tree[o].cell != c for c, o in lost):
            return  # back, or not a module of the seed's plan (reconfiguration)
        parallel = bool(self.branch)  # parallel: grown as the schedule's holds order it
        decision = decide(tree, dict(self.members), (o for _, o in lost), tree[lost[0][1]].parent,
                          self.holds if parallel else None)  # fmt: skip
        if not decision.feasible:
            fx.events.append(("vacancy_closed", f"cell {cell} cannot be reached again and no "
                              "blocking part opens it", "WARN"))  # fmt: skip
            return
        if not decision.roots:
            self.watch[cell] = decision.watch
            return
        after_lost = tuple((o, c) for c, o in lost)  # the lost part first, or as scheduled
        roots = tuple((tree[r].cell, r) for r in decision.roots)
        waits = tuple((r, after_lost if decision.lost_first else self.holds.get(r, ()))
                      for r in decision.roots)  # fmt: skip
        msg = BusMessage(BusKind.DISMANTLE, self.robot, None, cell=cell,
                         leaving=frozenset(decision.roots), cells=roots, holds=waits)  # fmt: skip
        removed = frozenset(tree[m].cell for m in decision.removed)
        self.regrow.update(removed)
        self.dismantled[cell] = removed
        fx.bus.append(msg)
        fx.events.append(("dismantle", f"cell {cell} is closed in: modules "
                          f"{', '.join(str(r) for r in decision.roots)} leave with their "
                          f"subtrees ({len(decision.removed)} modules) and grow again",
                          "INFO"))  # fmt: skip
        self.on_dismantle(msg, t, fx)

    # ------------------------------------------------------------------ taking parts off
    def on_dismantle(self, msg: BusMessage, t: float, fx: Effects) -> None:
        """The seed's order to take a blocking part off (broadcast), or a parent's to leave
        with the own subtree (to this module)."""
        if msg.to is not None:
            self.leave_for_repair("blocking", fx)
            return
        roots = {c for c, _ in msg.cells}
        for c in roots:
            if c in self.members:
                self.members[c] = -1  # leaving: its unit's unlock is no loss
        if self.org_id in msg.leaving:
            self.leave_for_repair("blocking", fx)
            return
        waits = dict(msg.holds)
        for side in self.children:
            c = self.child_cell(side)
            if c in roots:
                org = next(o for cc, o in msg.cells if cc == c)
                self.regrow_sides[side] = waits.get(org, ())
        for sess in self.sessions.values():
            if sess.repair and self.child_cell(sess.side) == msg.cell:
                sess.gone = tuple(sorted(set(sess.gone) | roots))

    def leave_for_repair(self, reason: str, fx: Effects) -> None:
        """Leave the organism with the own subtree (cut off, or part of a blocking part):
        each child is told to leave too; this module goes once they have."""
        if self.leaving:
            return
        self.leaving, self.leave_reason = True, reason
        kind = BusKind.CUT if reason == "cut_off" else BusKind.DISMANTLE
        for child in sorted(self.children.values()):
            fx.bus.append(BusMessage(kind, self.robot, child))
        text = "cut off from the seed" if reason == "cut_off" else "in the way of a vacancy"
        fx.events.append((reason, f"module {self.org_id} leaves: {text}", "INFO"))

    def child_gone(self, side: int, robot: int, t: float) -> None:
        """A child that left for a repair: grow it again from the own plan, once the
        vacancy it was in the way of is filled."""
        if side not in self.regrow_sides:
            return
        self._forget_growth(robot)
        waits = self.regrow_sides.pop(side)
        part = self.part(side)
        org = part.root if part is not None else -1
        self._regrow_session(side, org, part, t, waits)

    def _forget_growth(self, robot: int) -> None:
        """A child gone before its subtree was reported built: its DONE will never come; the
        module that grows the subtree again reports instead (parallel: its DONE is awaited
        once it docks; sequential: the token waits for it)."""
        self.open_children.discard(robot)
        if self.waiting_child == robot:
            self.waiting_child = -1  # the repaired child, once docked

    # ------------------------------------------------------------------ calling again
    def repair_held(self, sess: Session, t: float, fx: Effects) -> bool:
        """A repair session waits (no beacon) while its cell or approach is not clear (its
        range sensor, ``sess.blocked``) or the blocking part it waits for is on the map."""
        if sess.gone:  # a blocking root that left may grow again: it has gone once
            sess.gone = tuple(c for c in sess.gone if c in self.members)
        why = ""
        if sess.blocked:
            why = "its cell or approach is not clear yet"
        elif any(c in self.members for c in sess.gone):
            why = "the blocking part is still there"
        if not why:
            if sess.phase == HELD and not (sess.waits and self._missing_cells(sess)):
                sess.phase, sess.since = "calling", t
                fx.events.append(("released", f"side {sess.letter} released: the way is "
                                  "clear", "INFO"))  # fmt: skip
            return False
        if sess.phase == HELD:
            return True
        if sess.phase in UNENGAGED:
            sess.phase, sess.since, sess.invitee = HELD, t, None
            sess.candidates.clear()
            sess.priority.clear()
            fx.events.append(("held", f"side {sess.letter} held: {why}", "INFO"))
            return True
        return False

    def _missing_cells(self, sess: Session) -> bool:
        return any(self.members.get(w[1], -1) < 0 for w in sess.waits)  # lane pairs: as holds

    def filled(self, cell: Cell, t: float, fx: Effects) -> None:
        """A module joined at ``cell``: the seed ticks it off and counts a vacancy there as
        repaired."""
        if self.parent is not None:
            return
        self.regrow.discard(cell)
        if cell in self.vacancies:
            self.repairs.append(t - self.vacancies.pop(cell))
            fx.events.append(("repaired", f"cell {cell} filled after {self.repairs[-1]:.1f} s",
                              "INFO"))  # fmt: skip
        for v, removed in list(self.dismantled.items()):
            if not removed & self.regrow:  # the blocking part is back: watch it again
                del self.dismantled[v]
        for v in list(self.lost_parts):
            if not any(c in self.regrow for c, _ in self.lost_parts[v]):
                del self.lost_parts[v]  # all back
                self.watch.pop(v, None)
            elif v not in self.dismantled and cell in self.watch.get(v, ()):
                self._look(v, t, fx)  # it docked on the way in: is the way still open?
