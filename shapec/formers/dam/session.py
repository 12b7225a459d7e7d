"""A recruitment session on one side of a docked module, and what a module's tick asks for.

A session's phases: CALLING (the beacon is on; candidates answer), INVITED (the smallest
candidate ID, or with ``--lock-avoidance priority`` the highest priority, was asked), HELD
(parallel: waiting for the modules the compiler's schedule docks first), ENGAGED (the recruit
answered MSG-InRange and approaches; the beacon is off), LOCKING (MSG-DockingReady came; the
docking units lock; if they do not, back to ENGAGED while the recruit docks again, at most
``dock_retries`` times), WAITING (after a failed recruit, ``recruit_wait`` seconds of silence).
"""

from __future__ import annotations

from dataclasses import dataclass, field

from shapec.formers.dam.holds import HoldEntry
from shapec.formers.dam.messages import BusMessage, SwarmMessage
from shapec.lattice import Cell

#: One entry of the sequential plan: (recruiter org id, side letter).
PlanEntry = tuple[int, str]

CALLING, INVITED, ENGAGED, LOCKING, WAITING = "calling", "invited", "engaged", "locking", "waiting"
HELD = "held"
#: Phases a missing hold sends back to HELD (the recruit is not yet on its way).
UNENGAGED = (CALLING, INVITED, WAITING)


@dataclass
class Session:
    """Recruiting one module on one side."""

    side: int  # own side index 0..3
    letter: str  # plan side letter (F R B L for the seed, L M R for others)
    new_org: int  # organism id the recruited module will get
    branch: tuple[str, ...] = ()  # parallel: what the new module receives
    size: int = 1  # parallel: modules in the new module's subtree (its ids are contiguous)
    waits: tuple[HoldEntry, ...] = ()  # parallel: modules docked before this side calls
    phase: str = CALLING
    since: float = 0.0
    invitee: int | None = None
    candidates: set[int] = field(default_factory=set)
    priority: dict[int, float] = field(default_factory=dict)  # candidate -> its priority
    lock_failures: int = 0  # dockings of the current recruit whose units did not lock
    first_candidate: float = 0.0  # when the first of the current candidates answered
    # The last beacon message and what it was made from (phase, invitee, organism points).
    message: tuple[object, ...] = field(default=(), repr=False, compare=False)
    relayed: bool = False  # called relay_after with no candidate: relayed from then on
    # The relayed beacon and what it was made from (the beacon message, the map's version).
    relay: tuple[object, ...] = field(default=(), repr=False, compare=False)
    # The mouth last found: (the map, its length and rewrites then, the cell searched from,
    # the mouth, the box of the cells the search looked at; ``relay.mouth_in``)
    mouth: tuple[object, ...] = field(default=(), repr=False, compare=False)
    # Called wide_call_after with no candidate: the beacon it was made from and the wide call.
    wide: tuple[object, ...] = field(default=(), repr=False, compare=False)
    # Since when no recruit has been on its way to this side (the session's start, then each
    # recruit's end): what a time-out reports as "no recruit answered for".
    quiet_since: float = -1.0
    repair: bool = False  # recruits for a vacancy (self-repair): no token, no DONE awaited
    # Self-repair: the plan part a sequential repair hands its new module with a token
    plan_start: int = 0
    plan: tuple[PlanEntry, ...] = ()
    gone: tuple[Cell, ...] = ()  # cells of a blocking part that must be off the map first
    blocked: bool = False  # the range sensor reports the cell or its approach not clear

    def __post_init__(self) -> None:
        if self.quiet_since < 0.0:
            self.quiet_since = self.since

@dataclass
class Effects:
    """What a module asks of the world and the channels in one tick."""

    swarm: list[SwarmMessage] = field(default_factory=list)
    bus: list[BusMessage] = field(default_factory=list)
    locks: list[tuple[int, int, int, Cell, int]] = field(default_factory=list)
    unlock: bool = False
    events: list[tuple[str, str, str]] = field(default_factory=list)  # kind, text, level
