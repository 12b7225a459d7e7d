"""Progress shown by what is done: a live line on a terminal, plain lines for logs, or nothing.

A former's reports (``formers.base.Progress``: a DAM run's simulated clock with its docked
count) and a planner's dicts (A*: phase, expansions, robots at goal, ...) are turned into one
``Reading``: done of total in a unit that means progress (docked modules, robots at their goal,
runs), the rest of the fields, the simulated clock and wall seconds. ``live_progress(mode)``
yields the callback for a planner or former: ``auto`` draws a bar only when stderr is a
terminal (a pipe or a log gets nothing, not even a blank line), ``plain`` writes one line at
most every ``PLAIN_EVERY_S`` wall seconds to stderr, ``off`` writes nothing.
"""

from __future__ import annotations

import sys
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from typing import Any

#: The values of ``--progress``.
MODES = ("auto", "plain", "off")
#: Plain mode: wall seconds between two lines (the first report and the last are always written).
PLAIN_EVERY_S = 2.0
PROGRESS_HELP = (
    "auto: a live bar on a terminal, nothing when stderr is a pipe or a file; plain: one "
    "line every few seconds, for logs; off: nothing."
)

#: Fields shown after the headline, in this order, with their labels; the rest are not shown.
LABELS = (
    ("phase", ""), ("expansions", "expansions"), ("open", "open"), ("best_f", "best f"),
    ("nodes", "configurations"), ("steps", "steps"), ("message", ""),
)  # fmt: skip


@dataclass(frozen=True)
class Reading:
    """One report as shown: ``done`` of ``total`` ``unit`` (total None: open-ended) and the rest."""

    done: int | None
    total: int | None
    unit: str
    detail: str  # the planner's other fields, e.g. "joint  expansions 1,204  open 9,310"
    clock: str  # "sim 95.1 s" (DAM: the simulated clock) or "" for a wall-clock search


def _number(v: Any) -> str:
    return f"{v:,}" if isinstance(v, int) else f"{v:.1f}" if isinstance(v, float) else str(v)


def read(report: Any, robots: int | None = None) -> Reading:
    """A former's Progress or a planner's dict as a Reading; ``robots``: the A* robot count."""
    fields = dict(getattr(report, "fields", report))
    done = total = None
    unit, clock = "", ""
    docked = fields.pop("docked", None)
    if isinstance(docked, str) and "/" in docked:  # DAM: "41/42" modules in the organism
        a, b = docked.split("/", 1)
        done, total, unit = int(a), int(b), "docked"
    if "at_goal" in fields:  # A* planners that move all robots at once
        done, total, unit = int(fields.pop("at_goal")), robots, "at goal"
    if getattr(report, "unit", "") == "s sim":
        clock = f"sim {float(report.done):.1f} s"
    parts = []
    for key, label in LABELS:
        if key in fields:
            text = _number(fields[key])
            parts.append(f"{label} {text}" if label else text)
    return Reading(done, total, unit, "  ".join(parts), clock)


def describe(report: Any, robots: int | None = None) -> str:
    """One line, e.g. ``docked 12/42  sim 95.1 s`` or ``joint  expansions 1,204  open 9,310``."""
    r = read(report, robots)
    head = ""
    if r.done is not None:
        head = f"{r.unit} {r.done}/{r.total}" if r.total is not None else f"{r.unit} {r.done}"
    return "  ".join(p for p in (head, r.detail, r.clock) if p)


def check_mode(flag: str, mode: str) -> str:
    from shapec.errors import OptionError

    if mode not in MODES:
        raise OptionError(flag, f"expected {', '.join(MODES)}; got {mode!r}")
    return mode


@contextmanager
def live_progress(
    mode: str | bool, label: str = "", robots: int | None = None
) -> Iterator[Callable[[Any], None] | None]:
    """The progress callback for ``mode`` (True = auto, False = off), or None for no display."""
    mode = {True: "auto", False: "off"}.get(mode, mode) if isinstance(mode, bool) else mode
    if mode == "off":
        yield None
    elif mode == "plain":
        with _plain(label, robots) as show:
            yield show
    else:
        with _bar(label, robots) as show:
            yield show


@contextmanager
def _plain(label: str, robots: int | None) -> Iterator[Callable[[Any], None]]:
    t0 = time.perf_counter()
    last: list[Any] = [None, -PLAIN_EVERY_S]  # the newest report, the wall time of the last line

    def line(report: Any) -> None:
        wall = time.perf_counter() - t0
        print(f"{label}  {describe(report, robots)}  wall {wall:.1f} s".strip(),
              file=sys.stderr, flush=True)  # fmt: skip
        last[1] = wall

    def show(report: Any) -> None:
        last[0] = report
        if time.perf_counter() - t0 - last[1] >= PLAIN_EVERY_S:
            line(report)

    yield show
    if last[0] is not None:
        line(last[0])  # where the run ended


@contextmanager
def _bar(label: str, robots: int | None) -> Iterator[Callable[[Any], None] | None]:
    from rich.console import Console

    console = Console(stderr=True)
    if not console.is_terminal:  # a pipe or a log: no bar, and no blank line either
        yield None
        return
    from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn

    with Progress(
        TextColumn(label), BarColumn(), TextColumn("{task.fields[line]}"), TimeElapsedColumn(),
        transient=True, console=console,
    ) as bar:  # fmt: skip
        task = bar.add_task("run", total=None, line="starting")

        def show(report: Any) -> None:
            r = read(report, robots)
            bar.update(task, total=r.total, completed=r.done or 0,
                       line=describe(report, robots))  # fmt: skip

        yield show


class RunCounter:
    """A sweep's progress: runs done of runs to do, by status, with the wall clock.

    A context manager; ``start(todo, skipped)`` and ``row(row)`` are the sweep's callbacks.
    ``auto`` draws a bar on a terminal (nothing on a pipe), ``plain`` writes a line per run.
    """

    def __init__(self, name: str, mode: str) -> None:
        self.name, self.mode = name, mode
        self.counts: dict[str, int] = {}
        self.todo = self.done = 0
        self.t0 = time.perf_counter()
        self.bar: Any = None
        self.task: Any = None

    def __enter__(self) -> RunCounter:
        if self.mode == "auto":
            from rich.console import Console

            console = Console(stderr=True)
            if console.is_terminal:
                from rich.progress import (
                    BarColumn,
                    MofNCompleteColumn,
                    Progress,
                    TextColumn,
                    TimeElapsedColumn,
                    TimeRemainingColumn,
                )  # fmt: skip

                self.bar = Progress(
                    TextColumn("[bold]{task.description}"), BarColumn(), MofNCompleteColumn(),
                    TextColumn("runs  {task.fields[counts]}"), TimeElapsedColumn(),
                    TextColumn("left"), TimeRemainingColumn(), console=console,
                )  # fmt: skip
        return self

    def __exit__(self, *exc: object) -> None:
        if self.task is not None:
            self.bar.__exit__(*exc)

    def counts_text(self) -> str:
        return " ".join(f"{s} {n}" for s, n in sorted(self.counts.items()))

    def start(self, todo: int, skipped: int) -> None:
        self.todo = todo
        label = self.name + (f" ({skipped} done before)" if skipped else "")
        if self.bar is not None:
            # the bar starts with the runs, not before: an error in the checks before them
            # stays one line
            self.bar.__enter__()
            self.task = self.bar.add_task(label, total=todo, counts="")
        elif self.mode == "plain":
            print(f"{label}: {todo} runs to do", file=sys.stderr, flush=True)

    def row(self, row: dict[str, Any]) -> None:
        self.done += 1
        self.counts[row["status"]] = self.counts.get(row["status"], 0) + 1
        if self.bar is not None:
            self.bar.update(self.task, advance=1, counts=self.counts_text())
        elif self.mode == "plain":
            wall = time.perf_counter() - self.t0
            print(f"{self.name}: runs {self.done}/{self.todo}  {self.counts_text()}  "
                  f"wall {wall:.1f} s", file=sys.stderr, flush=True)  # fmt: skip
