"""DAM messages: the swarm channel (with range) and the organism bus.

Swarm messages travel through the air: ``channels`` delivers each one to the robots within its
range of the sender, one control tick later. ``Recruitment`` is the recruiter's infra-red beacon:
it reaches only robots inside the half disc (range and sector) in front of the docking side. The
thesis' five swarm messages are here, plus the two answers the thesis' single-threaded simulator
did implicitly: ``Candidate`` (a Flocking robot that hears a beacon offers itself, so the
recruiter can ask candidates by ascending ID) and ``Restart`` (the thesis' "message about restart
of recruit": the recruit gave up and went back to Flocking).

The organism bus links docked robots (wired through the docking units): reliable, delivered to
organism members one tick later, used for the token with the edited plan, the symbol-sequence
branch with the holds of its subtree, welcome (the new member's organism id and lattice pose),
done and joined notices, and disassembly orders.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass, field
from enum import StrEnum

from shapec.lattice import Cell, Pose

Point = tuple[float, float]


class Kind(StrEnum):
    RECRUITMENT = "MSG-Recruitment"
    CANDIDATE = "MSG-Candidate"
    IN_RANGE = "MSG-InRange"
    EXPELLING = "MSG-Expelling"
    DOCKING_READY = "MSG-DockingReady"
    RESTART = "MSG-Restart"
    UNDOCKED = "MSG-UnDocked"


@dataclass(frozen=True)
class Beacon:
    """What a recruiter's beacon tells: where to go and what the organism looks like."""

    recruiter: int  # robot id of the recruiter
    side: int  # the recruiter's side index (0 F, 1 R, 2 B, 3 L)
    point: Point  # centre of the docking face
    normal: float  # world angle of the face's outward normal [rad]
    goal: Pose  # approach pose: approach_gap in front of the face, facing it
    dock: Pose  # the docked pose the robot ends in
    cell: Cell  # lattice cell of the new module, relative to the seed
    heading: int  # lattice heading of the new module
    organism: tuple[Point, ...] = ()  # world centres of the organism's modules


@dataclass(frozen=True)
class SwarmMessage:
    """One message on the swarm channel. ``to`` None = every robot in range."""

    kind: Kind
    sender: int
    origin: Point  # sender's position when sent (a receiver senses the bearing)
    range: float
    to: int | None = None
    recruiter: int | None = None  # the recruitment this message is about
    side: int | None = None  # and the recruiter's side it is about
    org_id: int | None = None  # UnDocked: the organism id the sender had
    beacon: Beacon | None = None  # Recruitment only
    priority: float = 0.0  # Candidate: the sender's priority (--lock-avoidance priority)
    # Recruitment: the organism relays the beacon from its pocket's mouth (``origin``), to
    # every free robot within ``range`` of it (``shapec.formers.dam.relay``)
    relayed: bool = False
    # Recruitment: the organism shines the beacon from every module, to every free robot within
    # ``range`` of one (a side nobody answered for ``wide_call_after``)
    wide: bool = False


class BusKind(StrEnum):
    TOKEN = "token"  # sequential: the token with the edited plan
    WELCOME = "welcome"  # to a newly docked robot: organism id, lattice pose, plan part
    DONE = "done"  # to the parent: my subtree is complete
    JOINED = "joined"  # to all members: a module joined at this cell
    COMPLETE = "complete"  # from the seed to all: the organism is complete
    LEAVE = "leave"  # from the seed to all: these organism ids leave (reconfiguration)
    LEFT = "left"  # to all: a module left the organism
    VACANT = "vacant"  # to all: a module lost its docking units; its cell is recruited again
    CUT = "cut"  # to a child: cut off from the seed's bus, leave with your subtree
    # from the seed to all: these modules leave with their subtrees for a vacancy (and grow
    # again); to a child: your parent leaves so, leave with your subtree
    DISMANTLE = "dismantle"


@dataclass(frozen=True)
class BusMessage:
    """One message on the organism bus; ``to`` is a robot id, None = every member."""

    kind: BusKind
    sender: int
    to: int | None = None
    org_id: int | None = None  # WELCOME: the receiver's id; JOINED/LEFT: the module's
    cell: Cell | None = None
    heading: int | None = None
    parent: int | None = None  # WELCOME: the parent's robot id
    plan_start: int = 0  # TOKEN: global index of the first plan entry
    plan: tuple[tuple[int, str], ...] = ()  # TOKEN: the edited plan
    branch: tuple[str, ...] = ()  # WELCOME (parallel): the symbol-sequence branch
    branch_offset: int = 0  # its index in the full sequence
    leaving: frozenset[int] = field(default_factory=frozenset)  # LEAVE: organism ids
    renumber: tuple[tuple[int, int], ...] = ()  # LEAVE: kept modules' (old id, target id)
    # WELCOME: the organism so far, (cell, org id) pairs in the sender's order (a
    # ``member_map.Known``: the receiver's map shares the organism's facts)
    cells: Iterable[tuple[Cell, int]] = ()
    # WELCOME (parallel): the holds of the receiver's subtree, (module id, ((id, cell), ...))
    holds: tuple[tuple[int, tuple[tuple[int, Cell], ...]], ...] = ()
