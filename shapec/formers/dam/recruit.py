"""A recruited robot's own approach: LocateBeacon -> Alignment -> Docking (or a failure).

One ``RecruitBrain`` per robot being recruited (rare, so plain per-robot Python). It sees only
its own pose, bump sensor, docking units, the robots its range sensor reports, and the
recruiter's beacon (which carries the organism's module centres). Its stages live in one
module each, mixed into the brain, which holds their common state:

* ``shapec.formers.dam.pcontrol``: ``pcontrol`` (the thesis): the P-controller, axis-aligned
  moves; any bump before Docking is a collision: the robot gives up;
* ``shapec.formers.dam.planned``: ``se2`` (default) and ``ompl``: plan an SE2 path with the
  robot's own planner (``shapec.formers.dam.planners``), follow it
  (``shapec.formers.dam.follow_path``), replan when blocked;
* ``shapec.formers.dam.drive_in``: Docking (face the side, drive in, wait for the lock);
* ``shapec.formers.dam.recruit_sensing``: the organism and the free robots as it senses them;
* here: the tick, which counts bumps and dispatches to the phase's stage.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from shapec.formers.dam.config import DamConfig
from shapec.formers.dam.drive_in import DockingApproach
from shapec.formers.dam.messages import Beacon
from shapec.formers.dam.pcontrol import ThesisApproach
from shapec.formers.dam.planned import PlannedApproach
from shapec.formers.dam.planners import Planner, approach_planner
from shapec.formers.dam.recruit_sensing import Rows
from shapec.formers.dam.steering import TURN_GAIN, Step
from shapec.lattice import Pose

__all__ = [
    "ALIGN_PHASES", "DOCK_PHASES", "LOCATE_PHASES", "TURN_GAIN", "WATCHED_PHASES",
    "Planner", "RecruitBrain", "Step", "approach_planner",
]  # fmt: skip

# Phases, grouped by the FSM state they belong to.
LOCATE_PHASES = ("turn", "navigate", "follow")
ALIGN_PHASES = ("align_x", "align_y")
DOCK_PHASES = ("face", "drive_in", "wait_lock", "back_off")
#: se2: phases in which a recruit that does not move when told to is wedged (see _watch_progress)
WATCHED_PHASES = (*LOCATE_PHASES, "face", "drive_in")
#: Phases in which a bump is a collision (LocateBeacon and Alignment).
_BUMP_PHASES = frozenset(LOCATE_PHASES + ALIGN_PHASES)


@dataclass
class RecruitBrain(ThesisApproach, PlannedApproach, DockingApproach):
    robot: int
    beacon: Beacon
    cfg: DamConfig
    t_start: float
    planner: Planner | None = None
    phase: str = ""
    path: np.ndarray | None = None
    replans: int = 0
    last_plan: float = -1e9
    ready_since: float = -1.0
    phase_since: float = 0.0
    plan_failures: int = 0
    waited: float = 0.0  # se2/ompl: seconds of failed plans waited out (robots in the way)
    queries: int = 0
    map_replans: int = 0  # sensed map: paths dropped for an obstacle sensed on the way
    dock_tries: int = 0  # dockings whose units did not lock
    locked_now: bool = False  # own front docking unit locked (sensor)
    vertex: int = 1  # planned: index of the path vertex being driven to
    predock: int = 0  # planned: index of the pre-dock vertex (the final straight run starts)
    _samples: tuple[np.ndarray | None, np.ndarray] = field(
        default=(None, np.zeros((0, 2))), repr=False, compare=False
    )  # the path and its points every 0.25 (what _blocked_ahead checks)
    _listed: tuple[np.ndarray | None, list[list[float]]] = field(
        default=(None, []), repr=False, compare=False
    )  # the path and its vertices as Python floats (what _drive_vertices follows)
    sensed_modules: Callable[[float], np.ndarray] | None = field(
        default=None, repr=False, compare=False
    )  # this tick's range sensor for docked modules (see tick)
    _known: tuple[object, np.ndarray, Rows] = field(
        default=(None, np.zeros((0, 2)), {}), repr=False, compare=False
    )  # the beacon's organism cells: (the tuple, as an array, its rows by lattice offset)
    _seen: tuple[object, tuple[tuple[int, int], ...], np.ndarray, Rows] = field(
        default=(None, (), np.zeros((0, 2)), {}), repr=False, compare=False
    )  # the last organism with sensed modules added: (the beacon's tuple, the added offsets,
    # the array, its rows), so the same knowledge is the same array from tick to tick
    _open_memo: tuple[object, ...] = field(default=(), repr=False, compare=False)
    # the last query without the sensed robots: (pose and static map, organism cells, found)
    touching: bool = False  # se2: the last tick's bump (a contact that lasts counts once)
    gave_way_at: float = -1.0  # se2/ompl: since when a free robot has stood in the slot ahead
    moved_at: tuple[float, float, float, float] | None = None  # se2: (t, x, y, phi) of the
    # last progress: a recruit that drives or turns without moving is wedged

    def __post_init__(self) -> None:
        self.phase = "turn" if self.cfg.approach == "pcontrol" else "follow"
        self.phase_since = self.t_start

    @property
    def fsm_state(self) -> str:
        if self.phase in LOCATE_PHASES:
            return "LOCATE_BEACON"
        if self.phase in ALIGN_PHASES:
            return "ALIGNMENT"
        return "DOCKING"

    def tick(
        self,
        t: float,
        pose: Pose,
        bumped: bool,
        scan: Callable[[float], np.ndarray],
        locked: bool = False,
        bump_bearing: float = 0.0,
        modules: Callable[[float], np.ndarray] | None = None,
    ) -> Step:
        """One control tick. ``scan(radius)`` returns the (k, 2) robot centres the robot senses;
        ``locked``: the front docking unit reports a lock; ``bump_bearing``: where the bump
        sensor felt the contact (robot frame, 0 ahead); ``modules(radius)``: the docked
        modules among the sensed robots (modules docked since the beacon's organism was sent
        are planned around as organism cells, not as robots)."""
        c = self.cfg
        self.locked_now = locked
        self.sensed_modules = modules
        if t - self.t_start > c.approach_timeout:
            return Step(0.0, 0.0, "fail", "approach timed out")
        if bumped and self.phase in _BUMP_PHASES:
            if c.approach == "pcontrol":
                return Step(0.0, 0.0, "fail", f"collision in {self.fsm_state}")
            graze = c.approach == "se2" and abs(math.cos(bump_bearing)) < math.cos(c.graze_angle)
            if not graze:
                # se2: a contact that lasts (the robot stands still to replan) counts once.
                if not (c.approach == "se2" and self.touching):
                    self.replans += 1
                    if self.replans > c.max_replans:
                        return Step(0.0, 0.0, "fail", "blocked: too many replans")
                self.path = None
                self._goto("follow", t)
        self.touching = bumped
        handler = getattr(self, f"_{self.phase}")
        step = handler(t, pose, scan)
        if c.approach == "se2" and step.outcome is None and self.phase in WATCHED_PHASES:
            return self._watch_progress(t, pose, step)
        return step
