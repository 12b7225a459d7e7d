"""The Former protocol: what every former (DAM, A*, a third one) takes and returns.

A former turns a ``FormTask`` (the organism to form, and optionally the organism to start
from, a map and a swarm size) plus a typed options object of its own into a former-specific
problem (``prepare``), then forms it (``form``) before a wall-clock deadline, drawing every
random number from one explicit ``numpy.random.Generator``, reporting progress through an
optional callback. The result is a ``FormResult``: one shared ``Status``, the former's finer
outcome as ``detail``, the run trace for the recorder, JSON-able statistics and the verdict of
the former's independent validator. The CLI and the sweeps see formers only through this
module and ``shapec.formers.registry``.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from enum import StrEnum
from pathlib import Path
from typing import TYPE_CHECKING, Any, Protocol, runtime_checkable

if TYPE_CHECKING:  # heavy modules stay out of the CLI's start-up
    import numpy as np

    from shapec.compiler.ir import Organism
    from shapec.maps import GridMap
    from shapec.trace import GridTrace, RunInfo, SimTrace


class Status(StrEnum):
    """How a run ended, the same words for every former."""

    FORMED = "formed"  # the organism stands (or the plan reaches it); see the verdict too
    TIMEOUT = "timeout"  # the time limit came first
    INFEASIBLE = "infeasible"  # it cannot be formed as posed (reason in the message)
    FAILED = "failed"  # the former gave up without a result (e.g. a search limit)


#: Exit codes shared by every command (README, "Exit codes").
EXIT_OK = 0  # formed / solved / everything checked
EXIT_NOT_FORMED = 1  # timeout, infeasible, failed; a check that found problems
EXIT_USAGE = 2  # a bad option or a bad input file
EXIT_INVALID = 3  # the independent validator refused the plan or the run


@dataclass(frozen=True)
class Verdict:
    """What an independent validator found: ``valid`` when ``problems`` is empty."""

    problems: tuple[str, ...] = ()

    @property
    def valid(self) -> bool:
        return not self.problems

    def __bool__(self) -> bool:
        return self.valid


@dataclass(frozen=True)
class Progress:
    """One progress report: ``done`` of ``total`` (None: open-ended) in ``unit``, plus fields."""

    done: float
    total: float | None
    unit: str
    fields: Mapping[str, int | float | str] = field(default_factory=dict)


ProgressFn = Callable[[Progress], None]


@dataclass(frozen=True)
class FormTask:
    """What the user asks a former to form: the goal organism and the world it starts in."""

    organism: Organism
    source: Organism | None = None  # reconfigure: the robots start as this organism
    grid: GridMap | None = None  # a map with obstacles
    robots: int | None = None  # swarm size; None: the former's default
    seed: int = 0  # recorded with the run; randomness itself comes from the Generator
    file: Path | None = None  # where the organism came from (for the record)
    source_file: Path | None = None
    map_file: Path | None = None
    #: further organisms formed at once from the same swarm (``shapec form A.org B.org``)
    extra: tuple[Organism, ...] = ()
    #: whether the run will be recorded: a former that checks the run's memory up front
    #: counts the recording only then (``--no-record``, a sweep without ``--record``)
    record: bool = True

    @property
    def organisms(self) -> tuple[Organism, ...]:
        """Every organism to form, the first one first."""
        return (self.organism, *self.extra)


@dataclass
class FormResult:
    """A finished run of any former."""

    former: str
    status: Status
    detail: str  # the former's own finer outcome word (e.g. A*'s "exact", "invalid_start")
    message: str
    verdict: Verdict
    statistics: dict[str, Any]  # JSON-able; what ``--json`` prints and summary.json holds
    trace: GridTrace | SimTrace | None  # what the recorder draws; None when there is nothing
    info: RunInfo | None = None  # the recording's static description
    native: Any = None  # the former's own result object, for its extra outputs

    @property
    def formed(self) -> bool:
        """Formed and accepted by the validator: the one success of a run."""
        return self.status is Status.FORMED and self.verdict.valid

    @property
    def exit_code(self) -> int:
        if self.status is Status.FORMED:
            return EXIT_OK if self.verdict.valid else EXIT_INVALID
        return EXIT_INVALID if not self.verdict.valid else EXIT_NOT_FORMED


@runtime_checkable
class Former(Protocol):
    """A former: options type, problem building, forming, and its human-readable outputs."""

    name: str
    description: str
    options_type: type

    def prepare(self, task: FormTask, options: Any, rng: np.random.Generator) -> Any:
        """The former's own problem for ``task`` (raises ShapecError on bad input)."""

    def form(
        self,
        problem: Any,
        options: Any,
        deadline: float | None,
        rng: np.random.Generator,
        progress: ProgressFn | None = None,
    ) -> FormResult:
        """Form ``problem``; ``deadline`` is a ``time.perf_counter()`` value or None. Every
        former honours it, whatever its own limit counts: past it the run ends as
        ``Status.TIMEOUT`` with what it has (a sweep's per-run budget comes this way)."""

    def text(self, result: FormResult, options: Any) -> str:
        """The human report of a finished run (what ``shapec form`` prints without --json)."""

    def write_outputs(self, result: FormResult, folder: Path) -> None:
        """Former-specific files of a run folder (beside summary.json and the recording)."""


def deadline_for(options: Any) -> float | None:
    """A wall-clock deadline from the options' ``wall_limit`` seconds (None: no wall limit)."""
    limit = getattr(options, "wall_limit", None)
    return None if limit is None else time.perf_counter() + limit


@dataclass(frozen=True)
class FormerPlugin:
    """What a former declares to the registry (the object its ``shapec.formers`` entry point
    names). Light on purpose: the CLI reads every plugin at start-up to build its flags, so
    the module defining it imports the options class only; the Former object is named by a
    ``"module:object"`` string and imported when a run needs it.
    """

    name: str  # what --algo says; must equal the entry point's name
    description: str  # one line, shown by shapec form --help
    options: type  # a frozen dataclass of OptionSpec fields (shapec.formers.options)
    former: str  # "module:object": the Former
    row: str = ""  # "module:function": FormResult -> the former's columns of a sweep table
    label: str = ""  # how help texts name it ("DAM", "A*"); default: the name
    #: The sweep table's own columns of this former, in order (the rest: the extra column).
    columns: tuple[str, ...] = ()
    #: Sweep-only spec keys the former's sweep runner reads beside its options.
    sweep_keys: frozenset[str] = frozenset()
    #: Another former's start-layout words this one accepts as its own (a sweep's ``start``
    #: axis names one layout for every former), e.g. ``{"lines": "vertical"}``.
    start_aliases: Mapping[str, str] = field(default_factory=dict)
    #: "module:function" ``(task, problem, options, path) -> list[str]``: warnings on the
    #: task printed before a run (raising ShapecError refuses it; a sweep calls it only when
    #: the options' ``strict`` is set). Empty: none.
    warnings: str = ""
    #: What ``shapec form --list-params`` / ``--list-faults`` print: "params" / "faults" ->
    #: "module:function" returning (name, default, meaning) rows.
    listings: Mapping[str, str] = field(default_factory=dict)
    #: "module:function" ``(task, options, extras, rng, layout) -> problem``: a sweep run's
    #: problem with the former's ``sweep_keys`` (``extras``); empty: ``Former.prepare``.
    sweep_prepare: str = ""
    #: "module:function" ``(task, option values, seed) -> {"arena", "seed_pose", "poses"}``:
    #: the start layout of this former's run, for another former to start from.
    start_layout: str = ""
    #: "module:function" ``(modules) -> "sequential" | "parallel"``: how the former recruits
    #: an organism of that size by default. A capability: ``shapec check`` and ``shapec
    #: import`` check formability for the order ``registry.recruitment`` finds (the default
    #: former's when it declares one). Empty: the former recruits in no such order.
    recruitment: str = ""
    #: "module:function" ``(params, given, option) -> None``: refuse a ``NAME=VALUE`` model
    #: parameter that a flag in ``given`` (field names) also sets. Empty: the options'
    #: ``param`` marks decide (``shapec.formers.options.check_param_conflicts``).
    conflicts: str = ""
    #: Whether the former forms several organisms at once (``FormTask.extra``).
    several: bool = False
    #: "module:function" ``(grid, starts, goals, labelled, name, config) -> problem``: the
    #: problem of a MovingAI scenario's starts and goals for ``form`` (``shapec plan``).
    #: Empty: the former does not plan scenarios (``registry.scenario_problem`` says so).
    scenario: str = ""

    @property
    def shown(self) -> str:
        return self.label or self.name
