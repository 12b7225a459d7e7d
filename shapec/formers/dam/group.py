"""Several organisms from one swarm: where each seed stands, and the organisms as one goal.

Every organism of a group gets its own seed robot (robots 0..K-1), its own plan and token, and
its own bus (the docking wiring of its members only). The run keeps one lattice frame: the
first organism's seed is cell (0, 0) and organism k's seed sits at the integer cell
``offset``, so the latch, the world's docked cells and the validator need no second frame.
The layout rule puts the organisms left to right, their bounding boxes ``margin`` sizes apart
(two approach zones, ``approach_gap`` in front of every face, and a lane of two robot sizes
between them) and vertically centred on the first; ``--seed-at X,Y;X,Y;...`` gives each seed's
world place instead (the offsets are the places' differences, rounded to cells). The group's
``combined`` organism (every module, ids consecutive, cells in the run's frame, one root per
organism) is what the run measures, records and validates against.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

from shapec.compiler.ir import Module, Organism
from shapec.errors import OptionError
from shapec.formers.dam.config import DamConfig, parse_seed_at
from shapec.formers.dam.holds import Holds
from shapec.lattice import Cell
from shapec.trace import Part

#: What separates the names of a group's organisms (run folders, the JSON's ``organism``).
JOIN = "+"


@dataclass(frozen=True)
class Member:
    """One organism of a group: its seed's cell in the run's frame, its first combined id."""

    organism: Organism
    offset: Cell
    first: int

    def cells(self) -> list[Cell]:
        """The organism's cells in the run's frame, by module id."""
        ox, oy = self.offset
        return [(cx + ox, cy + oy) for cx, cy in self.organism.cells()]

    def shift_holds(self, holds: Holds) -> Holds:
        """Parallel recruitment's holds with their cells moved into the run's frame."""
        ox, oy = self.offset
        return {k: tuple((i, (c[0] + ox, c[1] + oy)) for i, c in v) for k, v in holds.items()}


@dataclass(frozen=True)
class Group:
    """The organisms a run forms at once, and their union as one goal."""

    members: tuple[Member, ...]
    combined: Organism

    def __len__(self) -> int:
        return len(self.members)


def margin_for(cfg: DamConfig) -> int:
    """Sizes between two organisms' bounding boxes: both approach zones and a two-size lane."""
    return math.ceil(2 * (cfg.approach_gap + 1.0) + 2.0)


def group_of(organisms: Sequence[Organism], cfg: DamConfig, seed_at: str = "") -> Group:
    """The group of ``organisms``: placed by the layout rule, or at the ``;``-separated
    ``X,Y`` seed places of ``seed_at`` (one per organism; OptionError on ``--seed-at`` when
    they are not one each or bring two organisms closer than the margin)."""
    margin = margin_for(cfg)
    offsets = _given_offsets(organisms, seed_at) if seed_at else _row(organisms, margin)
    members, first = [], 0
    for org, offset in zip(organisms, offsets, strict=True):
        members.append(Member(org, offset, first))
        first += len(org)
    _check_apart(members, margin)
    return Group(tuple(members), combine(members))


def _bbox(org: Organism) -> tuple[int, int, int, int]:
    xs = [c[0] for c in org.cells()]
    ys = [c[1] for c in org.cells()]
    return min(xs), min(ys), max(xs), max(ys)


def _row(organisms: Sequence[Organism], margin: int) -> list[Cell]:
    """Left to right, bounding boxes ``margin`` apart, centred on the first one's middle."""
    _x0, y0, x1, y1 = _bbox(organisms[0])
    mid = (y0 + y1) // 2
    offsets: list[Cell] = [(0, 0)]
    right = x1
    for org in organisms[1:]:
        bx0, by0, bx1, by1 = _bbox(org)
        ox = right + margin + 1 - bx0
        offsets.append((ox, mid - (by0 + by1) // 2))
        right = ox + bx1
    return offsets


def _given_offsets(organisms: Sequence[Organism], seed_at: str) -> list[Cell]:
    parts = seed_at.split(";")
    if len(parts) != len(organisms):
        raise OptionError("--seed-at", f"{len(parts)} seed places for {len(organisms)} organisms"
                          " (give one X,Y each, separated by ';')")  # fmt: skip
    places = []
    for part in parts:
        place = parse_seed_at(part.strip())
        if not isinstance(place, tuple):
            raise OptionError("--seed-at", f"with several organisms each seed place is X,Y, "
                              f"got {part.strip()!r}")  # fmt: skip
        places.append(place)
    (x0, y0), rest = places[0], places[1:]
    return [(0, 0)] + [(round(x - x0), round(y - y0)) for x, y in rest]


def _check_apart(members: list[Member], margin: int) -> None:
    """Refuse two organisms whose bounding boxes come closer than ``margin`` sizes."""
    boxes = []
    for m in members:
        cells = m.cells()
        xs, ys = [c[0] for c in cells], [c[1] for c in cells]
        boxes.append((min(xs), min(ys), max(xs), max(ys)))
    for a in range(len(boxes)):
        for b in range(a):
            ax0, ay0, ax1, ay1 = boxes[a]
            bx0, by0, bx1, by1 = boxes[b]
            gap = max(bx0 - ax1, ax0 - bx1, by0 - ay1, ay0 - by1) - 1
            if gap < margin:
                raise OptionError(
                    "--seed-at",
                    f"organisms {b + 1} and {a + 1} ({members[b].organism.name}, "
                    f"{members[a].organism.name}) are {max(gap, 0)} sizes apart; they need "
                    f"{margin} (two approach zones and a lane)",
                )


def combine(members: Sequence[Member]) -> Organism:
    """The group's organisms as one: ids consecutive, cells in the run's frame, K roots."""
    modules = []
    for m in members:
        ox, oy = m.offset
        for mod in m.organism.modules:
            parent = None if mod.parent is None else mod.parent + m.first
            modules.append(Module(mod.id + m.first, parent, mod.side,
                                  (mod.cell[0] + ox, mod.cell[1] + oy), mod.heading))  # fmt: skip
    # Children given: the compiled organism derives them from one root, a group has K.
    children = tuple(tuple(c + m.first for c in kids) for m in members
                     for kids in m.organism.children)  # fmt: skip
    name = JOIN.join(m.organism.name for m in members)
    return Organism(name, tuple(modules), children=children)


def member_of(group: Group, cell: Cell) -> int | None:
    """Which organism of the group has a module at ``cell`` (None: none)."""
    for k, m in enumerate(group.members):
        if cell in set(m.cells()):
            return k
    return None


def parts(group: Group) -> list[Part]:
    """Each organism's name and slice of the combined organism's cells (the trace's goal)."""
    return [Part(m.organism.name, m.first, m.first + len(m.organism)) for m in group.members]
