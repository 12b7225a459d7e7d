"""Aggregate results rows: per group, the run counts, completion rate and mean/min/max of each
statistic (over completed runs by default, as the thesis reported its formation times).

A group is defined by field names; a name is looked up in the row, then in its placement, then
in its options, so ``start``, ``seed_at`` or ``heuristic`` group as easily as ``robots``.
"""

from __future__ import annotations

import math
import re
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from typing import Any, Literal

Row = dict[str, Any]


@dataclass(frozen=True)
class Summary:
    """Mean, minimum and maximum of the numeric values of one statistic in one group."""

    n: int
    mean: float | None
    min: float | None
    max: float | None
    integer: bool = False  # every value a whole number (a count): printed without decimals

    @classmethod
    def of(cls, values: Iterable[float]) -> Summary:
        vals = [float(v) for v in values]
        if not vals:
            return cls(0, None, None, None)
        whole = all(v.is_integer() for v in vals)
        return cls(len(vals), math.fsum(vals) / len(vals), min(vals), max(vals), whole)


@dataclass(frozen=True)
class Group:
    """One group of runs (e.g. one organism at one robot count over all seeds)."""

    key: tuple[Any, ...]
    runs: int
    completed: int
    statuses: dict[str, int]  # ok / crashed / timeout counts
    metrics: dict[str, Summary] = field(default_factory=dict)

    @property
    def completion_rate(self) -> float:
        return self.completed / self.runs if self.runs else 0.0


def value(row: Row, name: str) -> Any:
    """A field of a row: a column, else a placement entry, else an option."""
    if name in row and row[name] is not None:
        return row[name]
    for table in ("placement", "options"):
        inner = row.get(table) or {}
        if name in inner:
            return inner[name]
    return None


def _number(v: Any) -> float | None:
    if isinstance(v, bool):
        return float(v)
    if isinstance(v, int | float) and math.isfinite(v):
        return float(v)
    return None


def natural(text: str) -> tuple[tuple[int, float, str], ...]:
    """A text's sort key with its numbers compared as numbers: "3 locked" before "15 slipping"."""
    parts = re.findall(r"\d+(?:\.\d+)?|\D+", text)
    return tuple((0, float(p), "") if p[0].isdigit() else (1, 0.0, p) for p in parts)


def sort_key(key: tuple[Any, ...]) -> tuple[tuple[int, Any], ...]:
    # Numbers before text, None last, so 10 < 20 < 30 and mixed columns still sort; numbers
    # inside text sort as numbers (dam-faults' labels: 1, 3, 5, 6, 15 robots).
    out: list[tuple[int, Any]] = []
    for v in key:
        if v is None:
            out.append((2, ()))
        elif isinstance(v, int | float) and not isinstance(v, bool):
            out.append((0, v))
        else:
            out.append((1, natural(str(v))))
    return tuple(out)


def aggregate(
    rows: Iterable[Row],
    by: Sequence[str],
    metrics: Sequence[str],
    *,
    over: Literal["completed", "ok"] = "completed",
) -> list[Group]:
    """Groups of ``rows`` by the ``by`` fields, sorted; metrics over completed (or ok) runs."""
    buckets: dict[tuple[Any, ...], list[Row]] = {}
    for row in rows:
        buckets.setdefault(tuple(value(row, b) for b in by), []).append(row)
    groups = []
    for key in sorted(buckets, key=sort_key):
        members = buckets[key]
        statuses: dict[str, int] = {}
        for r in members:
            statuses[r.get("status") or "?"] = statuses.get(r.get("status") or "?", 0) + 1
        done = [r for r in members if r.get("status") == "ok" and r.get("completed")]
        pool = done if over == "completed" else [r for r in members if r.get("status") == "ok"]
        summaries = {}
        for m in metrics:
            nums = (_number(value(r, m)) for r in pool)
            summaries[m] = Summary.of(n for n in nums if n is not None)
        groups.append(Group(key, len(members), len(done), statuses, summaries))
    return groups
