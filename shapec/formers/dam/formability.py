"""Whether a DAM run's organism is provably formable in the mode the run will recruit in.

``shapec form`` prints the warnings and runs (a user may want to watch it fail); with
``strict`` (``--strict``, or a sweep's ``strict`` key) the organism is refused with every
diagnostic (``NotFormable``, exit 2). The check is the compiler's (``shapec.compiler.schedule``)
for the recruitment mode the prepared problem resolves (``auto`` by size).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from pathlib import Path

    from shapec.formers.base import FormTask
    from shapec.formers.dam.former import DamProblem


def formability_warnings(
    task: FormTask, problem: DamProblem, strict: bool, path: Path | None = None
) -> list[str]:
    """The rendered warnings for ``task``'s organism, read from ``path`` (default: the task's
    file), empty when it is provably formable or the run's recruitment mode has no check;
    raises ``NotFormable`` under ``strict``."""
    from shapec.compiler.diagnostics import NotFormable
    from shapec.compiler.diagnostics import formability_warnings as warnings_of
    from shapec.compiler.formability import RECRUIT_MODES

    recruit = problem.config.recruit_for(len(task.organism))
    if recruit not in RECRUIT_MODES:
        return []
    found, more = warnings_of(task.organism, path or task.file, recruit)
    if strict and found:
        raise NotFormable([w.as_error() for w in found], more)
    lines = [warning.render() for warning in found]
    if more:
        lines.append(f"warning: ... and {more:,} more modules that cannot be reached")
    return lines


def plugin_warnings(
    task: FormTask, problem: DamProblem, options: Any, path: Path | None = None
) -> list[str]:
    """``formability_warnings`` as the registry calls it (``FormerPlugin.warnings``)."""
    return formability_warnings(task, problem, options.strict, path)
