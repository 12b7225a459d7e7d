"""The DAM former's options (``shapec form --algo dam``, sweep specs): declared once, typed.

The options say how the run is set up (recruitment and its order, approach, seed place,
faults, whether an organism that is not provably formable is refused); the model's
parameters live in ``DamConfig`` and are reached with ``--param NAME=VALUE``. Light on purpose:
the CLI reads it at start-up to build its flags.
"""

from __future__ import annotations

import typing
from dataclasses import dataclass

from shapec.formers.dam.config import (
    SEED_PLACES,
    ApproachMode,
    LockAvoidance,
    RecruitMode,
    StartMode,
    parse_seed_at,
)
from shapec.formers.options import duration, opt


def _seed_place(text: str) -> str | None:
    parse_seed_at(text)  # raises an OptionError naming --seed-at
    return None


def _limit(value: float) -> str | None:
    """``duration``, or 0 for the limit by the organism (``DamConfig.timeout_for``)."""
    if value == 0:
        return None
    why = duration(value)
    return None if why is None else f"0 (by the organism) or a time limit: {why}"


@dataclass(frozen=True)
class DamOptions:
    """Everything a DAM run can be told besides the model's parameters."""

    recruit: str = opt(
        "auto", "--recruit", "auto (parallel above parallel_above = 10 modules, else "
        "sequential), sequential (the thesis' token) or parallel (Liu and Winfield's branches)",
        choices=typing.get_args(RecruitMode),
    )  # fmt: skip
    approach: str = opt(
        "se2", "--approach", "se2 (the square footprint planned by a lattice search), ompl (the "
        "same planned by OMPL RRTConnect in SE2) or pcontrol (the thesis' P-controller)",
        choices=typing.get_args(ApproachMode),
    )  # fmt: skip
    timeout: float = opt(
        0.0, "--timeout", "simulated time limit [s]; 0 = auto: 4 s a module or 12 s a "
        "docking on the critical path, whichever is more, at least the thesis' 400 s",
        check=_limit,
    )  # fmt: skip
    start: str = opt(
        "random", "--start", "start layout: random or lines (the thesis' two vertical lines)",
        choices=typing.get_args(StartMode),
    )  # fmt: skip
    seed_at: str = opt(
        "center", "--seed-at", f"seed place: {' | '.join(SEED_PLACES)} | X,Y",
        metavar="PLACE", check=_seed_place,
    )  # fmt: skip
    lock_avoidance: str = opt(
        "id", "--lock-avoidance", "id (ascending ID, the thesis) or priority (collisions "
        "lower a robot's priority)", choices=typing.get_args(LockAvoidance),
    )  # fmt: skip
    order: str = opt(
        "written", "--order", "written = recruit in the source's order; formable = re-order "
        "siblings so that every module stays reachable. Not provably formable: warnings, then "
        "the run", choices=("written", "formable"),
    )  # fmt: skip
    strict: bool = opt(
        False, "--strict", "refuse an organism that is not provably formable (exit 2; a sweep "
        "refuses such a run before any runs)",
    )  # fmt: skip
    params: tuple[str, ...] = opt(
        (), "--param", "override a model parameter, NAME=VALUE (repeatable; --list-params)",
        kind=list, metavar="NAME=VALUE",
    )  # fmt: skip
    faults: tuple[str, ...] = opt(
        (), "--fault", "inject a fault, NAME=VALUE (repeatable; --list-faults)",
        kind=list, metavar="NAME=VALUE",
    )  # fmt: skip

    @property
    def wall_limit(self) -> None:
        """The DAM's limit is simulated time (``timeout``), not the wall clock."""
        return None
