"""Organism membership: the map of the organism a module learned, and its changes.

A module knows the organism as a map lattice cell -> org id, learned from the welcome and the
JOINED / LEFT notices on the bus; from it and its own pose it derives the world centres of the
organism's modules that its beacon carries. ``Membership`` is that part of ``ModuleBrain``.
"""

from __future__ import annotations

from collections.abc import Callable

from shapec.formers.dam.geometry import direction_of
from shapec.formers.dam.member_map import MemberMap
from shapec.formers.dam.messages import BusKind, BusMessage
from shapec.formers.dam.session import Effects
from shapec.lattice import DIRECTIONS, Cell


class Membership:
    """The organism map of a ``ModuleBrain`` (the fields are the brain's)."""

    robot: int
    org_id: int
    cell: Cell
    heading: int
    pose: tuple[float, float, float]
    members: MemberMap
    children: dict[int, int]
    child_org: dict[int, int]
    leaving: bool
    _points: tuple[object, ...]
    child_gone: Callable[[int, int, float], None]  # self-repair (shapec.formers.dam.repair)

    def __setattr__(self, name: str, value: object) -> None:
        if name == "members" and type(value) is not MemberMap:
            # A new map shares the facts of the organism's maps: the one it replaces, or
            # the one it copies (a ``Known``: the WELCOME's organism so far).
            old = self.__dict__.get("members")
            facts = old.facts if isinstance(old, MemberMap) else None
            value = MemberMap(value, facts)  # type: ignore[arg-type]
            feed = old.following() if isinstance(old, MemberMap) else None
            if feed is not None:  # the bus's later JOINED notices reach the new map
                old.unfollow()
                value.follow(feed, self.robot)
        object.__setattr__(self, name, value)

    def organism_points(self) -> tuple[tuple[float, float], ...]:
        """World centres of the organism's modules, from the map and the own pose (the same
        tuple until the map or the pose changes; cells that joined are appended to it)."""
        members = self.members
        key = (members, members.rewrites, self.pose, self.cell)
        cached = self._points
        x, y = self.pose[0], self.pose[1]
        cx, cy = self.cell
        if cached and cached[0] is members and cached[1:4] == key[1:]:
            points: tuple[tuple[float, float], ...] = cached[4]  # type: ignore[assignment]
            if len(points) == len(members):
                return points
            new = members.cells_from(len(points))
            points += tuple((x + mx - cx, y + my - cy) for (mx, my) in new)
        else:
            points = tuple((x + mx - cx, y + my - cy) for (mx, my) in members)
        self._points = (*key, points)
        return points

    def _child_left(self, robot: int, org: int | None, t: float, fx: Effects) -> None:
        """MSG-UnDocked from a former child: forget it and tell the organism."""
        for side, child in list(self.children.items()):
            if child != robot:
                continue
            del self.children[side]
            self.child_gone(side, robot, t)
            d = direction_of(self.heading, side)
            cell = (self.cell[0] + DIRECTIONS[d][0], self.cell[1] + DIRECTIONS[d][1])
            self.members.pop(cell, None)
            fx.bus.append(BusMessage(BusKind.LEFT, self.robot, None, org_id=org, cell=cell))
            if self.is_seed:
                self._module_left(org, t, fx)

    def on_membership(self, msg: BusMessage, t: float, fx: Effects) -> None:
        """A JOINED, LEFT or LEAVE notice on the bus."""
        if msg.kind == BusKind.JOINED and msg.cell is not None and msg.org_id is not None:
            self.members[msg.cell] = msg.org_id
        elif msg.kind == BusKind.LEFT and msg.cell is not None:
            self.members.pop(msg.cell, None)
            if self.is_seed:
                self._module_left(msg.org_id, t, fx)
        elif msg.kind == BusKind.LEAVE:
            if self.org_id in msg.leaving:
                self.leaving = True
            elif msg.renumber:
                self.org_id = dict(msg.renumber).get(self.org_id, self.org_id)
                self.child_org = {}
            if msg.renumber:
                old_to_new = dict(msg.renumber)
                # Leaving modules stay on the map (id -1) until they are gone.
                self.members = {c: old_to_new.get(o, -1) for c, o in self.members.items()}
