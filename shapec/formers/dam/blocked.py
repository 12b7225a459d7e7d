"""Why a run that did not form left modules undocked: one ``Undocked`` per missing module.

Read at the end of a run from what the world and the controllers hold then: which cells are
docked (the world), what the parent's recruitment session on the module's side is doing (its
brain: held, calling, a recruit on its way), how often recruits for that cell gave up and why
(the controller's tally), and whether the docked modules have closed the cell in (the
compiler's lattice model, ``shapec.compiler.formability``: no straight-in approach is left).
Module ids are the compiler's (``shapec compile`` lists them), as the holds there are.
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Collection, Mapping
from dataclasses import dataclass, field
from typing import Any

from shapec.compiler.formability import Checker
from shapec.compiler.ir import Organism
from shapec.formers.dam.brain import ENGAGED, HELD, LOCKING, ModuleBrain, Session
from shapec.formers.dam.holds import runtime_ids
from shapec.lattice import Cell, child_pose

#: What kept a module out, in the order the report looks for it.
CAUSES = ("parent not docked", "closed in", "held", "recruit approaching", "no recruit answered",
          "approach failures", "parent not started")  # fmt: skip


@dataclass(frozen=True)
class Undocked:
    """A module never docked, and what blocked it at the end of the run.

    ``cause`` is one of ``CAUSES``; ``blockers`` the modules it names (the undocked parent,
    the docked modules that close the cell in, or the modules a hold still waits for);
    ``failures`` the recruits for this cell that gave up, by their reason; ``for_s`` how long
    the parent's side had been held or its recruit approaching, or, calling, how long no
    recruit had been on its way.
    """

    module: int
    cell: Cell
    cause: str
    blockers: tuple[int, ...] = ()
    failures: Mapping[str, int] = field(default_factory=dict)
    for_s: float = 0.0

    def text(self) -> str:
        names = ", ".join(str(b) for b in self.blockers)
        what = {
            "parent not docked": f"its parent, module {names}, is not docked",
            "closed in": f"closed in by modules {names}",
            "held": f"held: waits for modules {names}",
            "recruit approaching": f"a recruit is approaching ({self.for_s:.0f} s)",
            "no recruit answered": f"calling, no recruit answered for {self.for_s:.0f} s",
            "approach failures": f"calling again after {sum(self.failures.values())} failed "
            f"approaches, none on its way for {self.for_s:.0f} s",
            "parent not started": f"its parent, module {names}, docked but has not started "
            "recruiting yet",
        }[self.cause]
        return f"module {self.module} at {self.cell}: {what}"

    def to_json(self) -> dict[str, Any]:
        return {
            "module": self.module,
            "cell": list(self.cell),
            "cause": self.cause,
            "blockers": list(self.blockers),
            "approach_failures": dict(sorted(self.failures.items())),
            "for_s": round(self.for_s, 3),
        }


def undocked(
    org: Organism,
    docked: Collection[Cell],
    brains: Collection[ModuleBrain],
    failures: Mapping[Cell, Counter[str]],
    t: float,
) -> list[Undocked]:
    """Every module of ``org`` whose cell is not in ``docked`` (cells relative to the seed), in
    id order, with what blocked it at sim time ``t``: ``brains`` are the organism members'
    (their sessions), ``failures`` the recruits' give-ups by the cell they were called to."""
    have = set(docked)
    missing = [m for m in org.modules if m.cell not in have]
    if not missing:
        return []
    sessions: dict[Cell, tuple[ModuleBrain, Session]] = {}
    for brain in brains:
        for sess in brain.sessions.values():
            sessions[child_pose(brain.cell, brain.heading, sess.letter)[0]] = (brain, sess)
    at = {m.cell: m.id for m in org.modules}
    module_of = {r: m for m, r in enumerate(runtime_ids(org))}
    closed = _closed_in(org, {at[c] for c in have if c in at})
    out = []
    for m in missing:
        fails = dict(failures.get(m.cell, {}))
        parent = org.modules[m.parent] if m.parent is not None else None
        if parent is not None and parent.cell not in have:
            out.append(Undocked(m.id, m.cell, "parent not docked", (parent.id,), fails))
            continue
        if m.id in closed:
            out.append(Undocked(m.id, m.cell, "closed in", closed[m.id], fails))
            continue
        found = sessions.get(m.cell)
        if found is None:  # the parent's welcome is still on the bus
            assert parent is not None
            out.append(Undocked(m.id, m.cell, "parent not started", (parent.id,), fails))
            continue
        brain, sess = found
        since = max(0.0, t - sess.since)
        if sess.phase == HELD:
            waits = tuple(sorted(module_of.get(r, r) for r in brain.missing(sess)))
            out.append(Undocked(m.id, m.cell, "held", waits, fails, since))
        elif sess.phase in (ENGAGED, LOCKING):
            out.append(Undocked(m.id, m.cell, "recruit approaching", (), fails, since))
        else:  # calling (or waiting to call again): since the last recruit gave up
            quiet = max(0.0, t - sess.quiet_since)
            cause = "approach failures" if fails else "no recruit answered"
            out.append(Undocked(m.id, m.cell, cause, (), fails, quiet))
    return out


def _closed_in(org: Organism, docked: set[int]) -> dict[int, tuple[int, ...]]:
    """The undocked modules (whose parent is docked) that the docked modules ``docked`` leave
    no approach to in the lattice model, each with the modules that close it in."""
    checker = Checker(org)
    ident = checker.ident(org)
    cells = {checker.space.index[org.modules[k].cell] for k in docked}

    def free(j: int) -> bool:
        return j not in cells

    out: dict[int, tuple[int, ...]] = {}
    for m in org.modules[1:]:
        if m.id in docked or m.parent not in docked:
            continue
        if not checker.reachable(org, m.id, docked):
            out[m.id] = checker.explain(org, m.id, free, ident).blockers
    return out


#: Causes that only pass the block on: the module waits for another undocked module.
PASSED_ON = ("parent not docked", "held")
#: Stalled sides the summary names.
ROOTS_SHOWN = 3


def roots(rows: Collection[Undocked]) -> dict[int, int]:
    """For each undocked module, the stalled side that keeps it out: following its undocked
    parent (*parent not docked*) or the first undocked module its hold waits for (*held*)
    until a module blocked for a reason of its own (closed in, calling, a recruit on its
    way...). A whole subtree cut off, and every side held on it, share one root."""
    by_id = {r.module: r for r in rows}
    out: dict[int, int] = {}
    for row in rows:
        path: list[int] = []
        at = row
        while at.module not in out and at.module not in path and at.cause in PASSED_ON:
            path.append(at.module)
            nxt = next((by_id[b] for b in at.blockers if b in by_id), None)
            if nxt is None:
                break
            at = nxt
        root = out.get(at.module, at.module)
        for m in path:
            out[m] = root
        out.setdefault(at.module, root)
    return out


def summary(rows: list[Undocked]) -> str:
    """``"55 never docked: 40 held, 15 no recruit answered"`` (empty for none), and when
    modules only pass a block on, the stalled sides they come down to: ``"; 2 stalled sides:
    module 409 (approach failures) keeps 50 out, ..."``."""
    if not rows:
        return ""
    counts = Counter(r.cause for r in rows)
    parts = [f"{counts[c]} {c}" for c in CAUSES if counts[c]]
    text = f"{len(rows)} never docked: {', '.join(parts)}"
    if not any(r.cause in PASSED_ON for r in rows):
        return text
    cause = {r.module: r.cause for r in rows}
    kept = Counter(roots(rows).values())
    top = sorted(kept, key=lambda m: (-kept[m], m))
    named = ", ".join(f"module {m} ({cause[m]}) keeps {kept[m]} out" for m in top[:ROOTS_SHOWN])
    more = f", {len(top) - ROOTS_SHOWN} more" if len(top) > ROOTS_SHOWN else ""
    side = "stalled side" if len(top) == 1 else "stalled sides"
    return f"{text}; {len(top)} {side}: {named}{more}"
