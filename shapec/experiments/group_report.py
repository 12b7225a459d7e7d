"""The report's tables for runs that formed several organisms at once (a sweep's groups).

A group run's row holds one entry per organism (``organisms``: name, status, time formed,
modules docked and, for DAM, recruits). Two tables: per group (runs, formed = every organism
formed and the run valid, the time the last one formed, modules docked of all) and per organism
of a group (formed, time formed, modules docked, recruits). Times are DAM's simulated seconds
or A*'s plan steps, as the entries give them. A row without entries (a crashed or timed-out
run) counts as a run in which no organism formed.
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from typing import Any

from shapec.experiments.aggregate import Summary, sort_key, value
from shapec.experiments.cells import band, md_table

Row = dict[str, Any]
#: An entry's time formed and its unit, by former (DAM simulated seconds, A* plan steps).
_TIMES = (("time_formed_s", "s"), ("time_formed_steps", "steps"))


def entries(row: Row) -> list[dict[str, Any]]:
    """A row's organism entries (the table keeps them as JSON text in its extra column)."""
    raw = row.get("organisms")
    if isinstance(raw, str):
        try:
            raw = json.loads(raw)
        except json.JSONDecodeError:
            return []
    return [e for e in raw if isinstance(e, dict)] if isinstance(raw, list) else []


def is_group(row: Row) -> bool:
    """A run that formed several organisms (by its entries, or its label's ``+``)."""
    return len(entries(row)) > 1 or "+" in str(row.get("organism") or "")


def group_tables(rows: Sequence[Row]) -> str:
    """The per-group and per-organism tables (markdown), or "" when no row is a group's."""
    runs = [r for r in rows if is_group(r)]
    if not runs:
        return ""
    axes = _axes(runs)
    buckets: dict[tuple[Any, ...], list[Row]] = {}
    for r in runs:
        buckets.setdefault(tuple(value(r, a) for a in axes), []).append(r)
    keys = sorted(buckets, key=sort_key)
    per_group = [_group_line(k, buckets[k]) for k in keys]
    per_member = [line for k in keys for line in _member_lines(k, buckets[k])]
    heads = [{"organism": "group", "algo_label": "former"}.get(a, a) for a in axes]
    member_heads = [*heads, "organism", "formed", "time formed", "modules docked", "recruits"]
    return (
        "Several organisms per run: a group is formed when every organism of it is (and the "
        "run is valid); times are simulated seconds (DAM) or plan steps (A*), over the formed "
        "runs; modules docked over every run that returned its entries.\n\n"
        + md_table([*heads, "formed", "time last formed", "modules docked"], per_group)
        + "\n\nEach organism of a group:\n\n"
        + md_table(member_heads, per_member)
    )


def _axes(rows: Sequence[Row]) -> list[str]:
    """The group label and the former, then whatever else varies (robots, placements)."""
    axes = ["organism", "algo_label"]
    if len({str(r.get("robots")) for r in rows}) > 1:
        axes.append("robots")
    placement = sorted({k for r in rows for k in (r.get("placement") or {})})
    return axes + [k for k in placement if len({str(value(r, k)) for r in rows}) > 1]


def _unit(members: Sequence[Row]) -> tuple[str, str]:
    for r in members:
        for e in entries(r):
            for key, unit in _TIMES:
                if key in e:
                    return key, unit
    return _TIMES[0]


def _group_line(key: tuple[Any, ...], members: Sequence[Row]) -> list[str]:
    time_key, unit = _unit(members)
    formed = [r for r in members if r.get("status") == "ok" and r.get("completed")]
    last = Summary.of(max(e[time_key] for e in entries(r)) for r in formed
                      if entries(r) and all(e.get(time_key) is not None for e in entries(r)))
    docked = Summary.of(sum(int(e.get("modules_docked") or 0) for e in entries(r))
                        for r in members if entries(r))  # fmt: skip
    total = next((sum(int(e.get("modules") or 0) for e in entries(r))
                  for r in members if entries(r)), None)  # fmt: skip
    of = f" of {total}" if total is not None else ""
    return [*map(str, key), f"{len(formed)} of {len(members)}",
            _timed(band(last), unit, last), band(docked) + of]  # fmt: skip


def _member_lines(key: tuple[Any, ...], members: Sequence[Row]) -> list[list[str]]:
    """One line per organism of the group (by position: a group may hold one organism
    twice), named by the entries of its first run that returned them."""
    time_key, unit = _unit(members)
    first = next((entries(r) for r in members if entries(r)), [])
    out = []
    for k, proto in enumerate(first):
        mine = [entries(r)[k] for r in members if len(entries(r)) > k]
        formed = [e for e in mine if e.get("status") == "formed"]
        when = Summary.of(e[time_key] for e in formed if e.get(time_key) is not None)
        docked = Summary.of(int(e.get("modules_docked") or 0) for e in mine)
        recruits = Summary.of(int(e["recruits"]) for e in mine if e.get("recruits") is not None)
        name = f"{k + 1}. {proto.get('name', '?')}"
        out.append([*map(str, key), name, f"{len(formed)} of {len(members)}",
                    _timed(band(when), unit, when),
                    f"{band(docked)} of {proto.get('modules', '?')}", band(recruits)])  # fmt: skip
    return out


def _timed(text: str, unit: str, summary: Summary) -> str:
    return text if summary.n == 0 else f"{text} {unit}"
