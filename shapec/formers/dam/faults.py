"""Faults for DAM runs: message loss, sensor noise, wheel faults and docking imprecision.

The thesis (section 1.3) lists what real robots suffer; ``--fault NAME=VALUE`` (several allowed)
injects it. ``FaultSpec`` is the parsed, validated request; ``Faults`` is one run's injector, which
the fault decorators of the harness' rooms call (``LossySwarm``/``LossyBus`` for message
delivery, ``FaultySensors`` for sensor frames, ``FaultyWheels`` for wheel commands,
``FaultyLatch`` for docking). All
its randomness comes from one child of the run's Generator, split into one stream per kind of
fault, so the same seed gives the same faults, and a run without faults draws nothing.

Fault names (``--fault``):

* ``loss=P`` (both channels), ``swarm_loss=P``, ``bus_loss=P``: each delivery of a swarm message
  to one receiver is lost with probability P (final: the protocol's time-outs and repeated
  beacons must cope); a frame on the organism bus is lost with probability P and, the bus being
  wired with acknowledgements, sent again in the next tick (order per receiver is kept);
* ``range_noise=S`` (sizes), ``bearing_noise=DEG``: Gaussian noise with these standard deviations
  on the proximity readings (nearest robot, nearest wall/obstacle/organism surface, the range
  sensor's robot positions) and on the beacon's range and bearing (a recruit's position relative
  to its recruiter's docking face, and the range a candidate uses to pick the nearest beacon);
* ``lock=K`` robots' wheels lock at a random time in [0, ``lock_by``] s (default 60): the robot
  stops for good, becomes an obstacle, leaves any recruitment (its encoders tell it) and is never
  docked; ``slip=K`` robots' speeds are scaled by a factor drawn from [``slip_min``, 1]
  (default 0.5) for the whole run (the robot does not know);
* ``dock_error=S`` (sizes): a docking ends with a pose error of standard deviation S per axis;
  above ``latch_tolerance`` (default 0.1; not ``--param dock_tolerance``, the recruit's own)
  the docking units do not lock, and the recruit backs off
  and tries again (at most ``dock_retries`` times, a DamConfig parameter);
* ``drop=K`` docked modules lose their docking units at random times in [0, ``drop_by``] s
  (default 60; a time before any droppable module is docked waits for one): the module drives
  off as a free robot, its parent senses its unit unlock and reports the vacancy over the bus,
  and recruits a robot for the empty cell (self-repair, ``shapec.formers.dam.repair``; any
  module but the seed can drop once its subtree is built and quiet: the subtree, cut off from
  the bus, comes apart and is grown again).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from shapec import ranges
from shapec.errors import OptionError
from shapec.lattice import Pose, wrap_array

Point = tuple[float, float]


@dataclass(frozen=True)
class FaultSpec:
    """What to inject; every field 0 means no fault of that kind."""

    swarm_loss: float = 0.0  # probability a swarm message misses one receiver
    bus_loss: float = 0.0  # probability an organism-bus frame is lost (then resent)
    range_noise: float = 0.0  # std dev of range readings [sizes]
    bearing_noise_deg: float = 0.0  # std dev of bearing readings [degrees]
    lock: int = 0  # robots whose wheels lock
    lock_by: float = 60.0  # the lock times are uniform in [0, lock_by] [s]
    slip: int = 0  # robots whose wheels slip
    slip_min: float = 0.5  # their speed factor is uniform in [slip_min, 1]
    dock_error: float = 0.0  # std dev of the docking pose error per axis [sizes]
    dock_tolerance: float = 0.1  # the docking units lock only within this error [sizes]
    drop: int = 0  # docked modules that lose their docking units (self-repair)
    drop_by: float = 60.0  # the drop times are uniform in [0, drop_by] [s]
    # (--fault latch_tolerance; not --param dock_tolerance, the recruit's own tolerance)
    given: tuple[str, ...] = dataclasses.field(default=(), compare=False, repr=False)

    @property
    def active(self) -> bool:
        return any(
            getattr(self, f) for f in ("swarm_loss", "bus_loss", "range_noise",
                                       "bearing_noise_deg", "lock", "slip", "dock_error",
                                       "drop")
        )  # fmt: skip

    @property
    def noisy(self) -> bool:
        return self.range_noise > 0 or self.bearing_noise_deg > 0

    def as_dict(self) -> dict[str, Any]:
        data = dataclasses.asdict(self)
        del data["given"]
        return data

    def describe(self) -> str:
        """The given and the non-default fields as ``NAME=VALUE;...`` (empty without faults)."""
        base = FaultSpec()
        parts = [
            f"{SHOWN.get(f.name, f.name)}={getattr(self, f.name):g}"
            for f in dataclasses.fields(self)
            if f.name != "given"
            and (f.name in self.given or getattr(self, f.name) != getattr(base, f.name))
        ]
        return ";".join(parts)


#: Accepted names; ``loss`` sets both channels.
_ALIASES = {"bearing_noise": "bearing_noise_deg", "latch_tolerance": "dock_tolerance"}
#: Fields a summary and --list-faults name by their --fault name.
SHOWN = {"dock_tolerance": "latch_tolerance"}
_PROBABILITIES = ("swarm_loss", "bus_loss")
_COUNTS = ("lock", "slip", "drop")


def fault_names() -> list[str]:
    return ["loss", "swarm_loss", "bus_loss", "range_noise", "bearing_noise", "lock", "lock_by",
            "slip", "slip_min", "dock_error", "latch_tolerance", "drop", "drop_by"]  # fmt: skip


#: Each fault's unit and largest value (the least is 0): the one range check of shapec.ranges.
_UNITS: dict[str, tuple[str, float]] = {
    "loss": ("(probability)", 1.0), "swarm_loss": ("(probability)", 1.0),
    "bus_loss": ("(probability)", 1.0), "range_noise": ("sizes", 100.0),
    "bearing_noise": ("degrees", 360.0), "lock": ("robots", ranges.MAX_ROBOTS),
    "lock_by": ("s", ranges.MAX_SECONDS), "slip": ("robots", ranges.MAX_ROBOTS),
    "slip_min": ("(speed factor)", 1.0), "dock_error": ("sizes", 100.0),
    "latch_tolerance": ("sizes", 100.0), "drop": ("modules", ranges.MAX_ROBOTS),
    "drop_by": ("s", ranges.MAX_SECONDS),
}  # fmt: skip


def _number(option: str, name: str, text: str, whole: bool) -> float:
    label = f"fault {name}"
    value = ranges.parse_whole(option, text, label) if whole else ranges.parse_real(
        option, text, label
    )
    unit, high = _UNITS[name]
    return float(ranges.within(option, label, value, 0, high, unit))


def parse_faults(items: list[str], option: str = "--fault") -> FaultSpec:
    """A FaultSpec from ``NAME=VALUE`` items; a name given twice is an error."""
    changes: dict[str, Any] = {}
    for item in items:
        name, sep, text = item.partition("=")
        name = name.strip().replace("-", "_")
        if not sep or not name or not text.strip():
            raise OptionError(option, f"expected NAME=VALUE, got {item!r}")
        if name == "dock_tolerance":  # once a fault's name too, with another default
            raise OptionError(option, "fault dock_tolerance is now latch_tolerance (the pose "
                              "error under which the docking units lock with dock_error); "
                              "--param dock_tolerance is the recruit's own docking tolerance")
        if name not in fault_names():
            raise OptionError(option, f"unknown fault {name!r}; known: {', '.join(fault_names())}")
        targets = list(_PROBABILITIES) if name == "loss" else [_ALIASES.get(name, name)]
        value = _number(option, name, text.strip(), whole=name in _COUNTS)
        for target in targets:
            if target in changes:
                raise OptionError(option, f"fault {target} is given twice")
            changes[target] = int(value) if name in _COUNTS else value
    return FaultSpec(**changes, given=tuple(changes))


class Faults:
    """One run's fault injector; the rooms' fault decorators call its hooks."""

    def __init__(self, spec: FaultSpec, n: int, rng: np.random.Generator, free: list[int]) -> None:
        """``free``: the robots not docked at the start (wheel faults hit only those)."""
        self.spec, self.n = spec, n
        self._loss, self._noise, wheel, self._dock = rng.spawn(4)
        # The readings of docked modules (proximity, range sensor) draw from their own
        # stream, spawned after the others: the other readings keep their numbers.
        (self._module_noise,) = rng.spawn(1)
        k = min(spec.lock, len(free))
        pool = np.array(sorted(free), dtype=np.int64)
        victims = wheel.permutation(pool)
        self.lock_at = np.full(n, np.inf)
        self.lock_at[victims[:k]] = wheel.uniform(0.0, spec.lock_by, k)
        self.slip = np.ones(n)
        rest = victims[k:]
        m = min(spec.slip, len(rest))
        self.slip[rest[:m]] = wheel.uniform(spec.slip_min, 1.0, m)
        self.locked = np.zeros(n, dtype=bool)  # wheels locked now
        self.failed = np.zeros(n, dtype=bool)  # locked while free: out of the swarm for good
        self._bearing = math.radians(spec.bearing_noise_deg)
        self.dropped_swarm = 0
        self.dropped_bus = 0
        self.dock_failures = 0
        # Self-repair: when modules lose their docking units, from their own stream (spawned
        # last: the other faults keep their numbers) that also picks which module drops.
        (self.drop_rng,) = rng.spawn(1)
        self.drop_at = sorted(self.drop_rng.uniform(0.0, spec.drop_by, spec.drop).tolist())
        self.dropped: list[tuple[float, int]] = []  # (time, robot) of each drop done

    # ------------------------------------------------------------------ messages
    def keep_swarm(self, count: int) -> np.ndarray:
        """Which of ``count`` swarm deliveries arrive."""
        p = self.spec.swarm_loss
        if p <= 0 or count == 0:
            return np.ones(count, dtype=bool)
        keep = self._loss.random(count) >= p
        self.dropped_swarm += int(count - keep.sum())
        return keep

    def bus_frame_lost(self) -> bool:
        if self.spec.bus_loss <= 0:
            return False
        lost = bool(self._loss.random() < self.spec.bus_loss)
        self.dropped_bus += lost
        return lost

    # ------------------------------------------------------------------ sensors
    def proximity(
        self, dist: np.ndarray, bearing: np.ndarray, *, modules: bool = False
    ) -> tuple[np.ndarray, np.ndarray]:
        """Noisy copies of one range/bearing reading per robot (no reading stays none);
        ``modules``: a reading of docked modules."""
        if not self.spec.noisy:
            return dist, bearing
        n = len(dist)
        seen = np.isfinite(dist)
        noise = self._module_noise if modules else self._noise
        d = dist + noise.normal(0.0, self.spec.range_noise, n) * seen
        b = bearing + noise.normal(0.0, self._bearing, n) * seen
        return np.where(seen, np.maximum(d, 0.0), dist), wrap_array(b)

    def scan(
        self, scan: Callable[[int, float], np.ndarray], poses: np.ndarray, *, modules: bool = False
    ) -> Callable[[int, float], np.ndarray]:
        """Robot i's range sensor with noise on each reported robot's range and bearing;
        ``modules``: the sensor's docked-module reading."""
        if not self.spec.noisy:
            return scan
        noise = self._module_noise if modules else self._noise

        def noisy(i: int, radius: float) -> np.ndarray:
            pts = scan(i, radius)
            if not len(pts):
                return pts
            return np.array(
                [self._polar(poses[i, 0], poses[i, 1], p[0], p[1], noise) for p in pts]
            ).reshape(-1, 2)

        return noisy

    def _polar(
        self, ox: float, oy: float, x: float, y: float, noise: np.random.Generator | None = None
    ) -> Point:
        """(x, y) as seen from (ox, oy) through a noisy range and bearing sensor."""
        noise = self._noise if noise is None else noise
        r = math.hypot(x - ox, y - oy)
        a = math.atan2(y - oy, x - ox)
        r = max(0.0, r + float(noise.normal(0.0, self.spec.range_noise)))
        a += float(noise.normal(0.0, self._bearing))
        return ox + r * math.cos(a), oy + r * math.sin(a)

    def beacon_view(self, poses: np.ndarray) -> Callable[[int, Point], Pose]:
        """Robot i's position relative to a beacon at ``point`` through the noisy IR receiver
        (range and bearing from the docking face); its heading comes from its own compass."""

        def view(i: int, point: Point) -> Pose:
            x, y = self._polar(point[0], point[1], float(poses[i, 0]), float(poses[i, 1]))
            return x, y, float(poses[i, 2])

        return view

    # ------------------------------------------------------------------ wheels
    def update_wheels(self, t: float, docked: np.ndarray) -> list[tuple[int, bool]]:
        """Lock the wheels whose time has come; (robot, was free) for each new lock."""
        new = np.flatnonzero(~self.locked & (self.lock_at <= t + 1e-9))
        out = []
        for i in new:
            self.locked[i] = True
            free = not bool(docked[i])
            self.failed[i] = free
            out.append((int(i), free))
        return out

    def wheels(self, v: np.ndarray, w: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The wheel speeds the robots actually get: locked ones stop, slipping ones slow."""
        if not self.locked.any() and self.spec.slip == 0:
            return v, w
        gain = np.where(self.locked, 0.0, self.slip)
        return v * gain, w * gain

    # ------------------------------------------------------------------ docking
    def dock_error(self) -> float:
        """The pose error one docking ends with (0 without the fault)."""
        s = self.spec.dock_error
        if s <= 0:
            return 0.0
        ex, ey = self._dock.normal(0.0, s, 2)
        return float(math.hypot(ex, ey))

    def counts(self) -> dict[str, Any]:
        """What happened, for the statistics."""
        return {
            "dropped_swarm": self.dropped_swarm,
            "dropped_bus": self.dropped_bus,
            "dock_failures": self.dock_failures,
            "locked_robots": [int(i) for i in np.flatnonzero(self.locked)],
            "failed_robots": [int(i) for i in np.flatnonzero(self.failed)],
            "slipping_robots": [int(i) for i in np.flatnonzero(self.slip < 1.0)],
            **({"dropped_modules": [r for _, r in self.dropped]} if self.spec.drop else {}),
        }
