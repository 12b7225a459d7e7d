"""A planner's progress reports (``progress`` callbacks) shown as one live line on stderr.

``live_progress(enabled)`` is a context manager yielding the callback to pass to a planner
or a former (it takes a planner's dict or a ``formers.base.Progress``; None when disabled or
stderr is not a terminal, so pipes and ``--json`` stay clean); rich redraws the line in place
and clears it when the planner returns.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from contextlib import contextmanager
from typing import Any

#: Keys shown first, in this order, with their labels; the rest follow as key=value.
LABELS = (
    ("phase", ""), ("expansions", "expansions"), ("open", "open"), ("best_f", "best f"),
    ("nodes", "configurations"), ("steps", "steps"), ("at_goal", "at goal"),
    ("message", ""),
)  # fmt: skip


def describe(report: Any) -> str:
    """One line of a report, e.g. ``joint  expansions 1,204  open 9,310  best f 12.4  0.8 s``."""
    fields = getattr(report, "fields", report)  # a formers.base.Progress, or a planner's dict
    if "elapsed_s" not in fields and hasattr(report, "done"):
        fields = {**fields, "elapsed_s": float(report.done)}
    report = fields
    parts = []
    for key, label in LABELS:
        if key not in report:
            continue
        v = report[key]
        text = f"{v:,}" if isinstance(v, int) else f"{v:.1f}" if isinstance(v, float) else str(v)
        parts.append(f"{label} {text}" if label else text)
    if "elapsed_s" in report:
        parts.append(f"{report['elapsed_s']:.1f} s")
    return "  ".join(parts)


@contextmanager
def live_progress(enabled: bool) -> Iterator[Callable[[Any], None] | None]:
    if not enabled:
        yield None
        return
    from rich.console import Console
    from rich.live import Live
    from rich.text import Text

    console = Console(stderr=True)
    if not console.is_terminal:
        yield None
        return
    with Live(Text("planning ..."), console=console, transient=True,
              refresh_per_second=4) as live:  # fmt: skip

        def show(report: Any) -> None:
            live.update(Text(describe(report)))

        yield show
