"""The algorithms a sweep can run: every former of ``shapec.formers.registry``, plus columns.

A run function has the signature ``fn(run: RunSpec, ctx: RunContext) -> Mapping[str, object]``
and is named as a ``"module:function"`` string, so worker processes import a former only when
they run it. Every registered former runs through ``shapec.experiments.adapters:run_former``
(the Former protocol); a spec may name its own runner too. The mapping must hold ``status``
(the shared former status word) and may hold ``completed`` (bool; default: the status is
"formed"), ``recording`` (a path) and any scalar statistics. Statistics named in ``stats``
get their own column in the results table; others go to its ``extra`` JSON column. Names
starting with ``wall_`` are wall-clock figures: they differ between machines and are left out
of row equality.
"""

from __future__ import annotations

from dataclasses import dataclass, fields

from shapec.formers import registry
from shapec.formers.base import FormerPlugin

#: Status words that count as "the organism was formed".
SUCCESS: frozenset[str] = frozenset({"formed"})
RUNNER = "shapec.experiments.adapters:run_former"
CHECKER = "shapec.experiments.adapters:check_run"


@dataclass(frozen=True)
class Algorithm:
    """One entry of the sweep's algorithm table."""

    name: str
    runner: str  # "module:function"
    options: frozenset[str] | None  # accepted option names (None: any)
    stats: tuple[str, ...]  # statistics with their own column, in order
    description: str = ""
    checker: str | None = None  # "module:function": builds a run's inputs without running it


#: Keys every former reads from a sweep spec beside its own options.
COMMON_KEYS = frozenset({"from"})
def _algorithm(plugin: FormerPlugin) -> Algorithm:
    """A former's sweep entry: its options, its sweep-only keys and its own columns."""
    names = frozenset(f.name for f in fields(plugin.options))
    return Algorithm(
        name=plugin.name, runner=RUNNER, options=names | COMMON_KEYS | plugin.sweep_keys,
        stats=plugin.columns, description=plugin.description, checker=CHECKER,
    )  # fmt: skip


ALGORITHMS: dict[str, Algorithm] = {p.name: _algorithm(p) for p in registry.plugins()}


def lookup(name: str) -> Algorithm | None:
    """The registered algorithm called ``name``, or None."""
    return ALGORITHMS.get(name)
