"""What ``shapec compile`` prints: a text report for people and a JSON object for tools.

JSON keys (stable; other tools read them): ``name``, ``description``, ``modules`` (``{id,
parent, side, cell: [x, y], heading}``), ``dam`` (``plan``: ``[[recruiter, side], ...]``;
``edited_plans``: per module id the half-open slice ``[start, end]`` of ``plan`` it receives
with the token; ``sequence``: side letters joined by spaces; ``symbols``: the 4-character
symbols joined by spaces; ``branches``: per module id, one ``[start, end]`` slice of the
sequence tokens per child, in recruitment order; ``holds``: ``{"17": [9, 12], ...}``, the
modules that must be docked before a module is recruited in parallel, see
``compiler.schedule``), ``goal_cluster`` (``[[x, y], ...]`` by id) and ``formability``
(sequential recruitment: ``formable``, ``problems``: ``[{module, cell, approach, blockers,
occupied_by}]``; ``parallel``: the same two keys for parallel recruitment with the holds, and
``depth`` and ``critical_path`` of the schedule; see ``compiler.formability``). Slices keep
the JSON linear in the organism's size (lists would be quadratic for long chains).
"""

from __future__ import annotations

import itertools
import json
from collections.abc import Iterator

from shapec.compiler import dam
from shapec.compiler.formability import Checker
from shapec.compiler.goal import goal_cluster
from shapec.compiler.ir import Organism
from shapec.compiler.schedule import Schedule, parallel_schedule

ARROWS = "^>v<"  # heading 0..3: the way a module's front faces
#: Above these sizes the text report abbreviates (the JSON always has everything).
MAX_PICTURE_WIDTH = 120
MAX_CELLS_DRAWN = (200, 120)  # one character per cell up to this width and height
MAX_LIST_LINES = 40
MAX_TOKENS = 600


def branch_slices(org: Organism) -> list[list[tuple[int, int]]]:
    """For each module, the ``[start, end)`` token range of each child's branch in the sequence.

    Child c's branch runs from the symbol that enters it to its pairing zero; module m's
    received sequence is its own branch (the whole sequence for the seed).
    """
    n = len(org.modules)
    enter, leave = [0] * n, [0] * n
    pos = 0
    stack: list[tuple[bool, int]] = [(True, c) for c in reversed(org.children[0])]
    while stack:
        entering, mid = stack.pop()
        if entering:
            enter[mid] = pos
            stack.append((False, mid))
            stack.extend((True, c) for c in reversed(org.children[mid]))
        else:
            leave[mid] = pos
        pos += 1
    return [[(enter[c], leave[c] + 1) for c in org.children[m]] for m in range(n)]


def json_report(org: Organism) -> dict:
    """The organism and its lowerings as plain JSON-ready data."""
    seq = dam.sequence(org)
    checker = Checker(org)
    schedule = parallel_schedule(org, checker)
    return {
        "name": org.name,
        "description": org.description,
        "modules": [
            {
                "id": m.id,
                "parent": m.parent,
                "side": m.side,
                "cell": [m.cell[0], m.cell[1]],
                "heading": m.heading,
            }
            for m in org.modules
        ],
        "dam": {
            "plan": [[p, s] for p, s in dam.plan_list(org)],
            "edited_plans": [[a, b] for a, b in dam.edited_plan_slices(org)],
            "sequence": " ".join(seq),
            "symbols": " ".join(dam.symbols(seq)),
            "branches": [[[a, b] for a, b in kids] for kids in branch_slices(org)],
            "holds": schedule.holds_json(),
        },
        "goal_cluster": [[x, y] for x, y in goal_cluster(org)],
        "formability": formability_report(org, checker, schedule),
    }


def formability_report(
    org: Organism, checker: Checker | None = None, schedule: Schedule | None = None
) -> dict:
    """``{formable, problems, parallel: {formable, problems, depth, critical_path}}`` for the
    JSON report."""
    checker = checker or Checker(org)
    schedule = schedule or parallel_schedule(org, checker)
    out = checker.check(org, "sequential").to_json()
    par = schedule.to_json()
    del par["holds"]  # in the DAM part
    out["parallel"] = par
    return out


def dumps(report: dict) -> str:
    """The JSON text of a report: one module per line, so diffs of golden files stay readable."""

    def one(value: object) -> str:
        return json.dumps(value, separators=(", ", ": "), ensure_ascii=False)

    def members(obj: dict, indent: str) -> list[str]:
        lines = []
        for key, value in obj.items():
            if key == "modules":
                rows = [f"{indent}  {one(m)}" for m in value]
                body = "[\n" + ",\n".join(rows) + f"\n{indent} ]" if rows else "[]"
            elif isinstance(value, dict) and value:
                body = "{\n" + ",\n".join(members(value, indent + " ")) + f"\n{indent} }}"
            else:
                body = one(value)
            lines.append(f"{indent} {one(key)}: {body}")
        return lines

    return "{\n" + ",\n".join(members(report, "")) + "\n}\n"


def picture(org: Organism) -> list[str]:
    """An ASCII picture, north up: ids with an arrow for the front, ``*`` on the seed.

    Too wide for a terminal: one character per cell instead, ``@`` the seed, ``#`` others;
    far too big: a note with the size.
    """
    cells = {m.cell: m for m in org.modules}
    xs = [x for x, _ in cells]
    ys = [y for _, y in cells]
    x0, x1, y0, y1 = min(xs), max(xs), min(ys), max(ys)
    width = len(str(len(org.modules) - 1)) + 3  # "*12^" plus a space
    w, h = x1 - x0 + 1, y1 - y0 + 1
    if w > MAX_CELLS_DRAWN[0] or h > MAX_CELLS_DRAWN[1]:
        return [f"({w} x {h} cells: too big to draw here; try shapec show)"]
    if w * width > MAX_PICTURE_WIDTH:
        rows = []
        for y in range(y1, y0 - 1, -1):
            row = "".join(
                "." if (x, y) not in cells else "@" if cells[(x, y)].id == 0 else "#"
                for x in range(x0, x1 + 1)
            )
            rows.append(row.rstrip("."))
        return rows
    rows = []
    for y in range(y1, y0 - 1, -1):
        row = ""
        for x in range(x0, x1 + 1):
            m = cells.get((x, y))
            tag = "." if m is None else f"{'*' if m.id == 0 else ''}{m.id}{ARROWS[m.heading]}"
            row += tag.rjust(width)
        rows.append(row.rstrip())
    return rows


def _tokens(items: list[str], indent: str = "  ", width: int = 96) -> list[str]:
    """Items wrapped into lines; cut after MAX_TOKENS with a note."""
    shown = items[:MAX_TOKENS]
    lines, line = [], indent
    for item in shown:
        if len(line) + len(item) + 1 > width and line.strip():
            lines.append(line.rstrip())
            line = indent
        line += item + " "
    if line.strip():
        lines.append(line.rstrip())
    if len(items) > len(shown):
        lines.append(f"{indent}... {len(items) - len(shown):,} more (see --format json)")
    return lines or [indent + "-"]


MAX_ROW = 160


def _per_module(rows: Iterator[str], total: int, what: str) -> list[str]:
    """The first rows of ``total`` (made lazily: all of them would be quadratic for long
    chains), each cut to ``MAX_ROW`` characters."""
    shown = [
        r if len(r) <= MAX_ROW else r[: MAX_ROW - 4] + " ..."
        for r in itertools.islice(rows, MAX_LIST_LINES)
    ]
    if total <= MAX_LIST_LINES:
        return shown
    more = total - MAX_LIST_LINES
    return [*shown, f"  ... {more:,} more {what} (see --format json)"]


def _head(items: list[str], a: int, b: int) -> list[str]:
    """``items[a:b]``, but no more than a row can show (``MAX_ROW`` items of >= 1 character)."""
    return items[a : min(b, a + MAX_ROW)]


def text_report(org: Organism) -> str:
    """The report ``shapec compile`` prints by default."""
    seq = dam.sequence(org)
    plan = dam.plan_list(org)
    entries = [f"{p}:{s}" for p, s in plan]
    out = [f"organism {org.name}" + (f": {org.description}" if org.description else "")]
    out.append(f"{len(org.modules):,} modules; the seed is module 0 at (0, 0) facing north")
    out += ["", "picture (north up; id, then an arrow for the module's front; * the seed):"]
    out += ["  " + row for row in picture(org)]
    out += ["", "plan (recruiter:side; entry i recruits module i + 1):", *_tokens(entries)]
    out += ["", "edited plans (the part of the plan each recruiter receives with the token):"]
    plans = [(m, a, b) for m, (a, b) in enumerate(dam.edited_plan_slices(org)) if b > a]
    rows = (f"  {m}: " + " ".join(_head(entries, a, b)) for m, a, b in plans)
    out += _per_module(rows, len(plans), "recruiters")
    out += ["", "sequence (side letters; a child's M is written B; 0 pairs a symbol):"]
    out += _tokens(seq)
    out += ["", "symbols (parent type, parent side, child type, child side):"]
    out += _tokens(dam.symbols(seq))
    out += ["", "branches (each recruiter's received sequence, split one per child):"]
    splits = [(m, kids) for m, kids in enumerate(branch_slices(org)) if kids]
    rows = (
        f"  {m}: " + " | ".join(" ".join(_head(seq, a, b)) for a, b in kids) for m, kids in splits
    )
    out += _per_module(rows, len(splits), "recruiters")
    out += ["", "goal cluster (cells (x, y) relative to the seed, x east, y north: y up; by id):"]
    out += _tokens([f"({x},{y})" for x, y in goal_cluster(org)])
    out += ["", "formability (can a square reach each module when it is recruited?):"]
    checker = Checker(org)
    schedule = parallel_schedule(org, checker)
    for recruit in ("sequential", "parallel"):
        problems = (
            checker.check(org, recruit).problems if recruit == "sequential" else schedule.problems
        )
        if not problems:
            out.append(f"  {recruit}: every module reachable")
            continue
        out.append(f"  {recruit}: {len(problems):,} modules cannot be reached:")
        out += _per_module((f"    {p.message()}" for p in problems), len(problems), "modules")
    out += _holds(schedule)
    out += ["", f"depth (dockings from the seed to the deepest module): {schedule.depth}"]
    critical = schedule.critical_path if schedule.formable else schedule.depth
    out.append(
        f"critical path (parallel: the longest chain of dockings, each after its parent and "
        f"its holds): {critical}"
    )
    return "\n".join(out) + "\n"


def _holds(schedule: Schedule) -> list[str]:
    """The parallel schedule's holds, briefly: one module per item."""
    if not schedule.formable:
        return []
    if not schedule.holds:
        return [
            f"  parallel holds: none (critical path {schedule.critical_path} dockings, "
            f"tree depth {schedule.depth})"
        ]
    head = (
        f"  parallel holds (module<-modules docked before it is recruited; critical path "
        f"{schedule.critical_path} dockings, tree depth {schedule.depth}):"
    )
    items = [f"{m}<-{','.join(map(str, h))}" for m, h in sorted(schedule.holds.items())]
    return [head, *_tokens(items, indent="    ")]
