"""The report's table cells: numbers, "mean (min–max)" bands and markdown tables."""

from __future__ import annotations

import math
from collections.abc import Sequence

from shapec.experiments.aggregate import Summary


def fmt(v: float | None, digits: int = 1) -> str:
    if v is None or (isinstance(v, float) and math.isnan(v)):
        return "–"
    if isinstance(v, int) and not isinstance(v, bool):
        return str(v)
    return f"{v:.{digits}f}"


def band(s: Summary, digits: int = 1) -> str:
    """``mean (min–max)``; a count's bounds without decimals, its mean with one if needed."""
    if s.n == 0:
        return "–"
    if s.integer and s.min is not None and s.max is not None and s.mean is not None:
        mean = str(int(s.mean)) if s.mean.is_integer() else f"{s.mean:.1f}"
        return f"{mean} ({int(s.min)}–{int(s.max)})"
    return f"{fmt(s.mean, digits)} ({fmt(s.min, digits)}–{fmt(s.max, digits)})"


def md_table(headers: Sequence[str], rows: Sequence[Sequence[str]]) -> str:
    lines = ["| " + " | ".join(headers) + " |", "|" + "---|" * len(headers)]
    lines += ["| " + " | ".join(r) + " |" for r in rows]
    return "\n".join(lines)
