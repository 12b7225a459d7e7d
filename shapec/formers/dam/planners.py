"""The approach planners a recruit follows, and what each robot knows when it plans.

The static part: none (``pcontrol``), the SE2 lattice search (``se2``,
``shapec.sim.lattice_approach``) or OMPL RRTConnect (``ompl``, ``shapec.sim.approach``), over
the arena and its static obstacles; the same collision model and path contract. A static
planner is shared: its ``solve`` changes nothing in it (the lattice planner's static clearance
memo is a function of the arena alone), so sharing it shares no robot's knowledge.

What a robot knows: the arena's walls; the organism's cells from the beacon (and the modules
its range sensor sees); the robots its range sensor sees; and the static obstacles, either
all of them (``map_knowledge=known``: a known static map, the default) or only those it has
sensed so far (``map_knowledge=sensed``: its range sensor's hits within ``sense_range``, kept
per robot for the whole run). Each robot plans through its own ``RobotPlanner``, which keeps
its own last outcome and its own obstacle knowledge; ``PlannerBank`` holds the static
planners: one over every obstacle, or one per set of sensed obstacles (built when first asked,
the most recent ones kept).
"""

from __future__ import annotations

from collections import OrderedDict
from collections.abc import Callable, Sequence
from typing import Any, Protocol

import numpy as np

from shapec.formers.dam.config import DamConfig

#: Sensed-map planners kept (each holds its static clearance fields).
BANK_SIZE = 64


class Planner(Protocol):
    """What a recruit plans with: ``plan`` a path (None: none) and ``last_status``, the
    outcome of its last query (an object with a ``name``)."""

    last_status: Any

    def plan(
        self,
        start: tuple[float, float, float],
        goal: tuple[float, float, float],
        *,
        blocked_cells: Sequence[tuple[float, float]] | np.ndarray = (),
        robots: np.ndarray | None = None,
    ) -> np.ndarray | None: ...


class StaticPlanner(Planner, Protocol):
    """A static planner: ``solve`` returns the outcome (``shapec.sim.footprint.ApproachPlan``)
    and changes nothing in the planner."""

    def solve(
        self,
        start: tuple[float, float, float],
        goal: tuple[float, float, float],
        *,
        blocked_cells: Sequence[tuple[float, float]] | np.ndarray = (),
        robots: np.ndarray | None = None,
    ) -> Any: ...


def approach_planner(
    cfg: DamConfig,
    width: float,
    height: float,
    seed: int,
    obstacles: list[np.ndarray],
    factory: Callable[..., StaticPlanner] | None = None,
    compiled: bool = False,
) -> StaticPlanner | None:
    """One static planner over the arena and ``obstacles``: none for ``pcontrol``, the SE2
    lattice planner for ``se2`` (``compiled``: its query as the compiled kernel, the same
    answers; worth numba's load time in big swarms), the OMPL SE2 planner for ``ompl``, or
    ``factory(width, height, seed, obstacles)`` when given."""
    if cfg.approach == "pcontrol":
        return None
    if factory is None:
        if cfg.approach == "se2":
            return _lattice_planner(width, height, seed, obstacles, compiled=compiled)
        factory = _ompl_planner
    return factory(width, height, seed, obstacles)


class PlannerBank:
    """The run's static planners (see the module doc): ``for_obstacles(None)`` is the one over
    every static obstacle, ``for_obstacles(known)`` the one over the obstacles with the indices
    ``known`` (a sorted tuple)."""

    def __init__(
        self,
        build: Callable[[list[np.ndarray]], StaticPlanner],
        obstacles: list[np.ndarray],
        compiled: bool = False,
    ) -> None:
        self.build, self.obstacles = build, obstacles
        self.compiled = compiled  # the run's compiled kernels (big swarms): see planner_bank
        self._all: StaticPlanner | None = None
        self._sensed: OrderedDict[tuple[int, ...], StaticPlanner] = OrderedDict()
        self.built = 0  # sensed-map planners built (a measure of the sensed map's cost)
        if compiled:  # numba's start-up in the run's setup, not in its first recruit's tick
            from shapec.formers.dam import recruit_kernels

            recruit_kernels.warm()
            self.for_obstacles(None)  # the planner over every obstacle loads its kernel

    def for_obstacles(self, known: tuple[int, ...] | None) -> StaticPlanner:
        if known is None:
            if self._all is None:
                self._all = self.build(self.obstacles)
            return self._all
        planner = self._sensed.get(known)
        if planner is None:
            planner = self.build([self.obstacles[k] for k in known])
            self.built += 1
            self._sensed[known] = planner
            if len(self._sensed) > BANK_SIZE:
                self._sensed.popitem(last=False)
        else:
            self._sensed.move_to_end(known)
        return planner


def planner_bank(
    cfg: DamConfig,
    width: float,
    height: float,
    seed: int,
    obstacles: list[np.ndarray],
    factory: Callable[..., StaticPlanner] | None = None,
    compiled: bool = False,
) -> PlannerBank | None:
    """The run's ``PlannerBank``: none for ``pcontrol``. ``compiled``: the lattice query
    (``approach_planner``) and the recruits' path checks (``recruit_kernels``) run compiled,
    the same answers; worth numba's load time in big swarms."""
    if cfg.approach == "pcontrol":
        return None
    return PlannerBank(lambda obs: approach_planner(cfg, width, height, seed, obs, factory,  # type: ignore[arg-type,return-value]
                                                    compiled),
                       obstacles, compiled)  # fmt: skip


class RobotPlanner:
    """One robot's planning state: the outcome of its last query and its queries' count, and
    with a sensed map the obstacles it has sensed (``learn``). It plans with the bank's static
    planner for what it knows."""

    def __init__(self, bank: PlannerBank, sensed: bool) -> None:
        self.bank = bank
        self.compiled = bank.compiled
        self.known: tuple[int, ...] | None = () if sensed else None
        self.last_status: Any = None
        self.queries = 0

    def learn(self, seen: np.ndarray) -> bool:
        """Sensed map: ``seen`` (bool per obstacle) is what the robot has sensed so far;
        whether it knows an obstacle it did not know before."""
        if self.known is None:
            return False
        known = tuple(int(k) for k in np.flatnonzero(seen))
        if known == self.known:
            return False
        self.known = known
        return True

    def plan(
        self,
        start: tuple[float, float, float],
        goal: tuple[float, float, float],
        *,
        blocked_cells: Sequence[tuple[float, float]] | np.ndarray = (),
        robots: np.ndarray | None = None,
    ) -> np.ndarray | None:
        outcome = self.bank.for_obstacles(self.known).solve(
            start, goal, blocked_cells=blocked_cells, robots=robots
        )
        self.last_status = outcome.status
        self.queries += 1
        return outcome.path


def _ompl_planner(
    width: float, height: float, seed: int, obstacles: list[np.ndarray] | None = None
) -> StaticPlanner:
    from shapec.sim.approach import OmplPlanner

    return OmplPlanner(width, height, seed=seed, static_obstacles=obstacles or ())


def _lattice_planner(
    width: float,
    height: float,
    seed: int,
    obstacles: list[np.ndarray] | None = None,
    *,
    compiled: bool = False,
) -> StaticPlanner:
    from shapec.sim.lattice_approach import LatticePlanner

    return LatticePlanner(
        width, height, seed=seed, static_obstacles=obstacles or (), compiled=compiled
    )
