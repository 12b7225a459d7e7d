"""The DAM former's one typed configuration: every parameter of the model, with its default.

Units: robot side = 1 (10 cm on the thesis' robots), seconds, degrees where the name says so.
Defaults come from the thesis and the calibration documented in docs/dam.md. Every
field can be overridden from the command line with ``--param NAME=VALUE``
(:func:`apply_params`); bad names and values raise ``OptionError`` naming the option.
"""

from __future__ import annotations

import dataclasses
import math
import typing
from dataclasses import dataclass
from typing import Any, Literal

from shapec import ranges
from shapec.errors import OptionError
from shapec.formers.robot import ROBOT, THESIS_TIMEOUT

RecruitMode = Literal["auto", "sequential", "parallel"]
ApproachMode = Literal["se2", "ompl", "pcontrol"]
StartMode = Literal["random", "lines"]
LockAvoidance = Literal["id", "priority"]
MapKnowledge = Literal["known", "sensed"]

#: Named seed places; any other value must be ``X,Y`` in arena units.
SEED_PLACES: tuple[str, ...] = (
    "center",
    "left",
    "right",
    "top",
    "bottom",
    "left-top",
    "right-bottom",
)


@dataclass(frozen=True)
class DamConfig:
    """All parameters of a DAM run. Field comments give the unit and where the value comes from."""

    # --- the swarm and the arena
    robots: int = 0  # swarm size; 0 = rule Five (5 x modules) up to modules + swarm_spare
    swarm_spare: int = 300  # robots beyond the modules once 5 x modules is more
    arena_width: float = 0.0  # sizes; 0 = auto (calibrated base, grown with the swarm)
    arena_height: float = 0.0  # sizes; 0 = auto
    arena_base: float = 45.0  # auto arena side for up to arena_base_robots robots (calibrated)
    arena_base_robots: int = 35  # above this the auto arena grows with the swarm
    arena_density: float = 0.04  # robots per unit area in an auto arena of more robots
    seed_at: str = "center"  # center|left|right|top|bottom|left-top|right-bottom|X,Y
    seed_wall_margin: float = 3.0  # sizes from the wall to the organism for named places
    start: StartMode = "random"  # random | lines (the thesis' two vertical lines)
    start_clearance: float = 1.6  # sizes: minimum centre distance between random starts
    timeout: float = 0.0  # simulated seconds; 0 = auto (timeout_for): timeout_per_module s a
    # module or timeout_per_docking s a docking on the critical path, at least the thesis' 400 s
    timeout_per_module: float = 4.0  # the auto limit per module (timeout = 0) [s]
    timeout_per_docking: float = 12.0  # the auto limit per docking on the critical path [s]
    robot_size_m: float = ROBOT.robot_size_m  # metres per robot size (distances in metres)

    # --- time
    dt: float = ROBOT.dt  # physics step [s]
    control_period: float = 0.1  # controller tick [s] (ARGoS' default 10 ticks/s)
    sample_period: float = ROBOT.sample_period  # trace sampling [s]

    # --- motion
    flock_speed: float = 1.7  # cruise speed in Flocking [sizes/s] (calibration: docs/dam.md)
    max_speed: float = ROBOT.max_speed  # speed limit of every controller [sizes/s]
    max_turn: float = ROBOT.max_turn  # turn-rate limit [rad/s]
    # A robot's body, its 0.02 contact skin included, is this wide; the lattice pitch (a
    # docked module's cell) is 1: the docking units bridge the gap (docs/dam.md, "Notches").
    body: float = ROBOT.body
    flock_turn: float = 0.3  # largest random turn rate in Flocking [rad/s] (docs/dam.md)
    flock_turn_change: float = 1.0  # mean time between random turn changes [s]
    recover_min: float = 0.4  # Recover turns at least this long [s]
    recover_max: float = 2.5  # and at most this long before trying Flocking again [s]
    wall_follow: float = 5.0  # after turning away from a wall, follow it for up to this [s]
    wall_follow_distance: float = 1.6  # keeping this far from it [sizes]
    wall_follow_gain: float = 3.0  # turn rate per radian of heading error along the wall
    wall_follow_gain_d: float = 1.0  # and per size of distance error [rad/s]
    recover_speed: float = 0.2  # forward speed while turning away [sizes/s]
    recover_backoff: float = 0.5  # a robot bumped ahead in Recover first backs off this long [s]
    recover_grace: float = 0.8  # after Recover, robots farther than grace_distance are ignored
    grace_distance: float = 1.3  # for this long, so a boxed-in robot can drive out [s, sizes]
    gain_v: float = ROBOT.gain_v  # P-controller: v = gain_v * Px'
    gain_w: float = ROBOT.gain_w  # P-controller: w = gain_w * Py'
    align_speed: float = 1.0  # axis-aligned moves and the final docking drive [sizes/s]
    follow_speed: float = 1.5  # se2/ompl: driving speed between path vertices [sizes/s]
    vertex_tolerance: float = 0.06  # se2/ompl: a vertex is reached this close [sizes]
    carrot_ahead: float = 0.4  # se2/ompl: the heading aims this far ahead on the segment [sizes]
    drive_heading_tolerance: float = 0.15  # se2/ompl: turn in place above this bearing error

    # --- sensing and messages
    recruit_range: float = 7.0  # beacon range [sizes]
    recruit_half_angle_deg: float = 90.0  # beacon sector half angle around the side normal
    reaction_distance: float = 2.5  # robots react to each other centre to centre [sizes]
    wall_reaction: float = 1.2  # distance to a wall that makes a robot turn away [sizes]
    comm_range: float = 12.0  # range of the other swarm messages [sizes]
    expel_range: float = 4.0  # MSG-Expelling pushes Flocking robots within this [sizes]
    sense_range: float = 7.0  # robots a recruit plans around lie within this [sizes]

    # --- recruitment and docking
    recruit: RecruitMode = "auto"  # auto | sequential (thesis) | parallel (Liu and Winfield)
    parallel_above: int = 10  # auto: parallel for organisms of more modules, else sequential
    holds: bool = True  # parallel: a side waits for the modules the compiler's schedule docks
    # first (off: every side calls at once, as Liu and Winfield)
    lane_holds: bool = True  # and the schedule's lane holds: no approach cell between two
    # docked modules (off: only the holds formability needs)
    lane_pairs: bool = False  # lane holds as lane pairs: a side waits only while the lane's
    # other side may dock first (off: the schedule's fixed choice, which chains the columns)
    approach: ApproachMode = "se2"  # se2 (lattice) | ompl (OMPL RRTConnect) in SE2 | pcontrol
    lock_avoidance: LockAvoidance = "id"  # candidates asked by ascending ID | priority
    map_knowledge: MapKnowledge = "known"  # se2/ompl: recruits plan around every static
    # obstacle (the known map) | only those their range sensor has seen (within sense_range)
    priority_drop: float = 1.0  # priority: a collision in LocateBeacon lowers it by this
    candidate_window: float = 0.5  # priority: candidates gathered this long before inviting [s]
    recruit_wait: float = 3.0  # recruiter waits after a failed recruit [s]
    relay_after: float = 8.0  # a side in a pocket calling this long with no candidate has
    # its call relayed from the pocket's mouth (shapec.formers.dam.relay) [s]; 0 = never
    wide_call_after: float = 60.0  # sequential, se2/ompl: a side calling this long with no
    # candidate is called from the whole organism from then on (every free robot within
    # recruit_range of a module hears it) [s]; 0 = never
    home_range: float = 0.0  # a Flocking robot farther than this from the organism's box as
    # it knows it (sensed or heard in a beacon) turns back to it (shapec.formers.dam.homing)
    # [sizes]; 0 = never
    invite_timeout: float = 0.5  # an invited robot that does not answer is dropped [s]
    # a recruit gives up after this long, or after the time to drive once around the
    # organism if that is longer (approach_timeout_for) [s]
    approach_timeout: float = 60.0
    approach_gap: float = 1.0  # goal: this many sizes in front of the docking side
    nav_switch_distance: float = 2.5  # pcontrol: navigation mode ends this far from the goal
    align_tolerance: float = 0.08  # position tolerance of the alignment moves [sizes]
    dock_tolerance: float = 0.12  # the docking units lock within this distance [sizes]
    dock_angle_tolerance_deg: float = 5.0  # and within this heading error
    dock_retries: int = 3  # a docking whose units do not lock is tried again this often
    lock_wait: float = 0.5  # a docked-in recruit waits this long for its units to lock [s]
    max_replans: int = 6  # se2/ompl: bumps or failed plans before a recruit gives up
    graze_angle_deg: float = 60.0  # se2: a bump this far or more from ahead and behind grazes
    # the side (a flush lane beside docked modules) and does not stop the recruit
    stall_time: float = 2.0  # se2: a recruit told to move that has not moved this long replans
    beacon_filter: float = 1.0  # a recruit's beacon fixes: running mean against its odometry [s]
    replan_interval: float = 0.5  # se2/ompl: at most one replan per this long [s]
    path_clearance: float = 1.1  # se2/ompl: a sensed robot this close to the path blocks it
    robot_wait: float = 10.0  # se2/ompl: failed plans waited out while robots are in the way [s]
    dock_speed: float = 1.5  # se2/ompl: top speed of the final drive in [sizes/s]
    dock_gain: float = 3.0  # se2/ompl: and its speed per size still to go [1/s]

    # --- obstacles
    obstacle_density: float = 0.0  # a random obstacle field blocking this arena fraction
    obstacle_cell: float = 2.0  # its grid cells [sizes]

    # --- disassembly (reconfiguration)
    leave_distance: float = 1.5  # a leaving module backs off this far before it is free
    leave_speed: float = 1.0  # [sizes/s]

    # --- validation
    overlap_tolerance: float = 0.25  # largest body penetration the validator accepts [sizes]

    @property
    def recruit_half_angle(self) -> float:
        return math.radians(self.recruit_half_angle_deg)

    @property
    def graze_angle(self) -> float:
        return math.radians(self.graze_angle_deg)

    @property
    def dock_angle_tolerance(self) -> float:
        return math.radians(self.dock_angle_tolerance_deg)

    def as_dict(self) -> dict[str, Any]:
        """JSON-serialisable dictionary of every field."""
        return dataclasses.asdict(self)

    def robots_for(self, modules: int) -> int:
        """The swarm size for an organism of ``modules`` modules: ``robots``, or when it is 0
        rule Five (5 x modules) up to modules + ``swarm_spare``."""
        if self.robots:
            return self.robots
        return min(5 * modules, modules + self.swarm_spare)

    def timeout_for(self, modules: int, critical_path: int = 0) -> float:
        """The simulated time limit for ``modules`` modules whose longest chain of dependent
        dockings is ``critical_path`` long: ``timeout``, or when it is 0 the larger of
        ``timeout_per_module`` seconds a module and ``timeout_per_docking`` seconds a docking
        on the critical path, at least the thesis' 400 s (so up to 100 modules on paths of up
        to 33 dockings it is 400 s; docs/dam.md, "Big organisms", has what it was chosen on).
        The size term covers sequential recruitment, whose every docking waits for the one
        before; the path term long chains such as a spiral, where parallel recruitment has
        nothing to do in parallel."""
        if self.timeout:
            return self.timeout
        return max(
            THESIS_TIMEOUT,
            self.timeout_per_module * modules,
            self.timeout_per_docking * critical_path,
        )

    def approach_timeout_for(self, width: int, height: int) -> float:
        """A recruit's approach limit for an organism whose box is ``width`` x ``height``
        cells: ``approach_timeout``, or the time to drive once around that box at
        ``follow_speed`` if longer. The robot invited may start on the far side of a wide
        organism (the smallest ID answering is invited, wherever it is) and then has to go
        round it: recruits did, and timed out a few sizes short, on a lettering 55 cells
        wide."""
        return max(self.approach_timeout, 2.0 * (width + height) / self.follow_speed)

    def recruit_for(self, modules: int) -> str:
        """The recruitment mode for ``modules`` modules (``auto`` resolved by size)."""
        if self.recruit != "auto":
            return self.recruit
        return "parallel" if modules > self.parallel_above else "sequential"

    def arena_for(self, robots: int) -> tuple[float, float]:
        """The arena size: the given one, or the calibrated base for up to arena_base_robots
        robots, grown to ``arena_density`` robots per unit area for more."""
        side = self.arena_base
        if robots > self.arena_base_robots:
            side = max(side, math.sqrt(robots / self.arena_density))
        w = self.arena_width or side
        h = self.arena_height or side
        return float(w), float(h)


#: Fields that must be strictly positive.
_POSITIVE = {
    "arena_base",
    "arena_base_robots",
    "arena_density",
    "timeout_per_module",
    "timeout_per_docking",
    "robot_size_m",
    "dt",
    "control_period",
    "sample_period",
    "flock_speed",
    "max_speed",
    "max_turn",
    "body",
    "flock_turn_change",
    "recover_max",
    "gain_v",
    "gain_w",
    "align_speed",
    "follow_speed",
    "vertex_tolerance",
    "carrot_ahead",
    "drive_heading_tolerance",
    "recruit_range",
    "recruit_half_angle_deg",
    "reaction_distance",
    "comm_range",
    "sense_range",
    "approach_timeout",
    "approach_gap",
    "nav_switch_distance",
    "align_tolerance",
    "dock_tolerance",
    "dock_angle_tolerance_deg",
    "leave_distance",
    "leave_speed",
    "invite_timeout",
    "overlap_tolerance",
    "lock_wait",
    "stall_time",
    "dock_speed",
    "dock_gain",
    "obstacle_cell",
}


_SIDE, _SECONDS, _ROBOTS = float(ranges.MAX_SIDE), ranges.MAX_SECONDS, ranges.MAX_ROBOTS
#: Each number's unit and largest value (the least is 0, or above 0 for ``_POSITIVE``): one
#: range check for every way a value comes in (flag, --param, sweep spec), before any run.
_UNITS: dict[str, tuple[str, float]] = {
    **dict.fromkeys(("robots", "swarm_spare", "arena_base_robots"), ("robots", _ROBOTS)),
    **dict.fromkeys(("arena_width", "arena_height", "arena_base", "seed_wall_margin",
                     "start_clearance", "wall_follow_distance", "grace_distance",
                     "vertex_tolerance", "carrot_ahead", "recruit_range", "reaction_distance",
                     "wall_reaction", "comm_range", "expel_range", "sense_range", "approach_gap",
                     "nav_switch_distance", "align_tolerance", "dock_tolerance",
                     "path_clearance", "obstacle_cell", "leave_distance",
                     "overlap_tolerance", "home_range"), ("sizes", _SIDE)),
    **dict.fromkeys(("timeout", "timeout_per_module", "flock_turn_change", "recover_min",
                     "recover_max", "wall_follow", "recover_backoff", "recover_grace",
                     "candidate_window", "recruit_wait", "relay_after", "wide_call_after",
                     "invite_timeout", "approach_timeout", "lock_wait", "stall_time",
                     "beacon_filter", "replan_interval", "robot_wait"), ("s", _SECONDS)),
    # steps of the simulation: a finer step or sample than this fills memory, not the model
    "dt": ("s", 1.0), "control_period": ("s", 10.0), "sample_period": ("s", 100.0),
    **dict.fromkeys(("flock_speed", "max_speed", "recover_speed", "align_speed", "follow_speed",
                     "leave_speed", "dock_speed"), ("sizes/s", 1000.0)),
    **dict.fromkeys(("max_turn", "flock_turn"), ("rad/s", 1000.0)),
    "drive_heading_tolerance": ("rad", math.pi),
    **dict.fromkeys(("wall_follow_gain", "wall_follow_gain_d", "gain_v", "gain_w", "dock_gain"),
                    ("(gain)", 1e6)),
    **dict.fromkeys(("recruit_half_angle_deg", "dock_angle_tolerance_deg",
                     "graze_angle_deg"), ("degrees", 360.0)),
    "arena_density": ("robots per unit area", 1.0),
    "robot_size_m": ("m", 100.0),
    "parallel_above": ("modules", 100_000),
    **dict.fromkeys(("dock_retries", "max_replans"), ("tries", 1000)),
    "priority_drop": ("(priority)", 1e6),
    "obstacle_density": ("(fraction of the arena)", 0.5),
}
#: Most cells of a random obstacle field (arena / obstacle_cell squared).
MAX_OBSTACLE_CELLS = 4_000_000


def _hints() -> dict[str, Any]:
    return typing.get_type_hints(DamConfig)


def field_names() -> list[str]:
    return [f.name for f in dataclasses.fields(DamConfig)]


def _convert(option: str, name: str, text: str, hint: Any) -> Any:
    """Parse one value for field ``name`` by its type hint."""
    if typing.get_origin(hint) is Literal:
        choices = typing.get_args(hint)
        if text not in choices:
            raise OptionError(option, f"{name} must be one of {', '.join(choices)}; got {text!r}")
        return text
    if hint is bool:
        low = text.lower()
        if low in ("1", "true", "yes", "on"):
            return True
        if low in ("0", "false", "no", "off"):
            return False
        raise OptionError(option, f"{name} expects true or false, got {text!r}")
    if hint is int:
        return ranges.parse_whole(option, text, name)
    if hint is float:
        return ranges.parse_real(option, text, name)
    return text


def choice(option: str, name: str, text: str) -> str:
    """A value for the Literal field ``name``, checked against its choices for ``option``."""
    value = _convert(option, name, text, _hints()[name])
    return str(value)


def parse_seed_at(text: str, option: str = "--seed-at") -> str | tuple[float, float]:
    """A named seed place, or an ``X,Y`` pair of numbers."""
    if text in SEED_PLACES:
        return text
    parts = text.split(",")
    if len(parts) == 2:
        try:
            x, y = float(parts[0]), float(parts[1])
        except ValueError:
            pass
        else:  # a place in the arena: finite, at most the widest arena
            for axis, v in (("X", x), ("Y", y)):
                if not math.isfinite(v):
                    raise OptionError(option, f"seed place {axis} must be finite, got {text!r}")
                ranges.within(option, f"seed place {axis}", v, 0, ranges.MAX_SIDE, "sizes")
            return x, y
    shown = text if len(text) <= 40 else text[:20] + "..."
    raise OptionError(option, f"expected one of {', '.join(SEED_PLACES)} or X,Y; got {shown!r}")


def validate(cfg: DamConfig, option: str = "--param") -> DamConfig:
    """Check ranges that a type alone does not express; returns ``cfg``."""
    for name, (unit, high) in _UNITS.items():
        value = getattr(cfg, name)
        if name == "obstacle_density":
            ranges.within(option, name, value, 0.0, high, unit)
            if value == high:
                raise OptionError(option, f"obstacle_density must be less than {high:g}")
        else:
            ranges.within(option, name, value, 0, high, unit, above=name in _POSITIVE)
    for name in _POSITIVE:
        if not getattr(cfg, name) > 0:
            raise OptionError(option, f"{name} must be positive, got {getattr(cfg, name)}")
    for name in ("robots", "arena_width", "arena_height", "seed_wall_margin", "start_clearance",
                 "recover_min", "recover_speed", "recover_backoff", "recover_grace",
                 "grace_distance",
                 "wall_reaction", "expel_range", "recruit_wait", "max_replans", "replan_interval",
                 "path_clearance", "dock_retries", "priority_drop",
                 "candidate_window", "swarm_spare", "parallel_above", "beacon_filter",
                 "robot_wait", "relay_after", "wide_call_after", "home_range",
                 "timeout"):  # fmt: skip
        if getattr(cfg, name) < 0:
            raise OptionError(option, f"{name} must not be negative, got {getattr(cfg, name)}")
    if not 0.0 <= cfg.graze_angle_deg <= 90.0:
        raise OptionError(option, f"graze_angle_deg must be in [0, 90], got {cfg.graze_angle_deg}")
    if not 0.04 < cfg.body <= 1.04:
        raise OptionError(option, f"body must be in (0.04, 1.04] (skin included), got {cfg.body}")
    if cfg.recruit_half_angle_deg > 180:
        raise OptionError(option, "recruit_half_angle_deg must be at most 180")
    if cfg.control_period < cfg.dt - 1e-12:
        raise OptionError(option, f"control_period ({cfg.control_period}) must be >= dt ({cfg.dt})")
    ratio = cfg.control_period / cfg.dt
    if abs(ratio - round(ratio)) > 1e-6:
        raise OptionError(option, "control_period must be a whole multiple of dt")
    if not 0.0 <= cfg.obstacle_density < 0.5:
        raise OptionError(
            option, f"obstacle_density must be in [0, 0.5), got {cfg.obstacle_density}"
        )
    if cfg.recover_min > cfg.recover_max:
        raise OptionError(option, "recover_min must not exceed recover_max")
    parse_seed_at(cfg.seed_at, option if option != "--param" else "--seed-at")
    if cfg.sample_period < cfg.dt - 1e-12:
        raise OptionError(option, f"sample_period ({cfg.sample_period}) must be >= dt ({cfg.dt})")
    if cfg.obstacle_density > 0 and cfg.arena_width and cfg.arena_height:
        cells = math.ceil(cfg.arena_width / cfg.obstacle_cell) * math.ceil(
            cfg.arena_height / cfg.obstacle_cell
        )
        if cells > MAX_OBSTACLE_CELLS:
            raise OptionError(option, f"the obstacle field would have {cells:,} cells (arena "
                              f"{cfg.arena_width:g} x {cfg.arena_height:g} / obstacle_cell "
                              f"{cfg.obstacle_cell:g}); at most {MAX_OBSTACLE_CELLS:,}")
    return cfg


def apply_params(cfg: DamConfig, params: list[str], option: str = "--param") -> DamConfig:
    """``cfg`` with each ``NAME=VALUE`` applied in order, then validated."""
    hints = _hints()
    changes: dict[str, Any] = {}
    for item in params:
        name, sep, text = item.partition("=")
        name = name.strip().replace("-", "_")
        if not sep or not name:
            raise OptionError(option, f"expected NAME=VALUE, got {item!r}")
        if name not in hints:
            known = ", ".join(field_names())
            raise OptionError(option, f"unknown parameter {name!r}; known: {known}")
        if name in changes:  # the last would silently win
            raise OptionError(option, f"parameter {name} is given twice")
        changes[name] = _convert(option, name, text.strip(), hints[name])
        if name == "seed_at":  # named here: validate() names --seed-at, the flag
            parse_seed_at(changes[name], option)
    return validate(dataclasses.replace(cfg, **changes), option)


def default_recruitment(modules: int) -> str:
    """The recruitment mode of a default DAM run for ``modules`` modules
    (``FormerPlugin.recruitment``: what ``shapec check`` and ``shapec import`` check)."""
    return DamConfig().recruit_for(modules)
