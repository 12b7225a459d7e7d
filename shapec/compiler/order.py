"""Formable orders: re-order siblings so that every module stays reachable when recruited.

Only orders a DAM token can carry are tried: a holder recruits its sides in some order, then
passes the token to those children in the same order, depth first (``ir.build``). The tree
and the cells stay; ids follow the new order. The search starts from the written order and
repairs it: for each module the check reports, the branches holding the modules that block
it are moved after the module's own branch at their lowest common ancestor, until the
organism is formable or no move is left. Sibling order matters only to sequential (token)
recruitment; parallel recruitment calls on every side at once.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

from shapec.compiler.formability import EXPLAIN_CANDIDATES, Checker, Formability, Problem
from shapec.compiler.ir import Module, Organism
from shapec.dsl.tree import TreeNode
from shapec.errors import Note, SourceError, Span

ORDERS: tuple[str, ...] = ("written", "formable")
MAX_ROUNDS = 64
#: Rounds x modules the search may spend (so big organisms get fewer rounds, at least 4).
ROUND_MODULES = 50_000
#: Rounds without fewer unreachable modules after which the search stops.
MAX_STALLED = 4
#: Problems explained in full in each round (the rest by a short search).
REPAIR_EXPLAINED = 8
#: Problems left at the end that the proof of "no order exists" is tried on.
PROVE = 10


def relabel(org: Organism, children: list[list[int]]) -> tuple[Organism, list[int]]:
    """``org`` with each module's children in the given order (``children`` in ``org``'s ids),
    renumbered as ``ir.build`` numbers them. Returns the organism and new id -> old id."""
    old_of: list[int] = [0]  # old ids in the new recruitment order
    stack = [0]  # old ids still to receive the token, next on top
    while stack:
        k = stack.pop()
        old_of.extend(children[k])
        stack.extend(reversed(children[k]))
    new_of = [0] * len(old_of)
    for new, old in enumerate(old_of):
        new_of[old] = new
    mods = []
    for new, old in enumerate(old_of):
        m = org.modules[old]
        parent = None if m.parent is None else new_of[m.parent]
        mods.append(Module(new, parent, m.side, m.cell, m.heading, m.span))
    return Organism(org.name, tuple(mods), org.description), old_of


def tree_of(org: Organism) -> TreeNode:
    """The written tree of an organism (children in recruitment order), without spans."""
    nodes: dict[int, TreeNode] = {}
    for m in reversed(org.modules):
        kids = tuple((org.modules[c].side or "F", nodes.pop(c)) for c in org.children[m.id])
        nodes[m.id] = TreeNode(children=kids)
    return nodes[0]


@dataclass
class _Tree:
    """The tree in the written ids: parents and depths, for lowest common ancestors."""

    parent: list[int]
    depth: list[int]

    @classmethod
    def of(cls, org: Organism) -> _Tree:
        parent = [m.parent if m.parent is not None else -1 for m in org.modules]
        depth = [0] * len(parent)
        for m in org.modules[1:]:  # a parent's id is always smaller
            depth[m.id] = depth[parent[m.id]] + 1
        return cls(parent, depth)

    def branches(self, a: int, b: int) -> tuple[int, int, int] | None:
        """(lca, child of lca towards a, child towards b), None if one is above the other."""
        while self.depth[a] > self.depth[b] + 1:
            a = self.parent[a]
        while self.depth[b] > self.depth[a] + 1:
            b = self.parent[b]
        if self.depth[a] > self.depth[b]:
            if self.parent[a] == b:
                return None
            a = self.parent[a]
        elif self.depth[b] > self.depth[a]:
            if self.parent[b] == a:
                return None
            b = self.parent[b]
        if a == b:
            return None
        while self.parent[a] != self.parent[b]:
            a, b = self.parent[a], self.parent[b]
        return self.parent[a], a, b


class NoFormableOrder(SourceError):
    """No sibling order found (or none exists) in which every module is reachable."""


def _after(constraints: dict[int, set[tuple[int, int]]], at: int, a: int, b: int) -> bool:
    """Would ``a`` before ``b`` at ``at`` close a cycle?"""
    edges = constraints.get(at, set())
    seen, todo = {b}, [b]
    while todo:
        x = todo.pop()
        if x == a:
            return True
        for u, v in edges:
            if u == x and v not in seen:
                seen.add(v)
                todo.append(v)
    return False


def _sorted_children(current: list[int], edges: set[tuple[int, int]]) -> list[int]:
    """``current`` re-ordered to respect ``edges`` (a before b), otherwise as it was."""
    left = list(current)
    out: list[int] = []
    while left:
        for x in left:
            if not any(v == x and u in left for u, v in edges):
                out.append(x)
                left.remove(x)
                break
    return out


def formable_order(org: Organism, checker: Checker | None = None) -> tuple[Organism, Formability]:
    """A sibling order of ``org`` in which sequential recruitment can reach every module.

    ``org`` itself (the same object) if it is formable already. Raises ``NoFormableOrder``
    naming the modules left unreachable otherwise (the error has no file attached).
    """
    checker = checker or Checker(org)
    best, result, old_of = best_order(org, checker)
    if result.formable:
        return best, result
    exhausted = False
    if _orders(org) <= EXHAUSTIVE_ORDERS:  # small: try every sibling order
        found = _every_order(org, checker)
        if found is not None:
            return found
        exhausted = True
    tree = _Tree.of(org)
    problems = [_written(p, old_of) for p in result.problems]
    proved = exhausted or any(_proved(checker, org, tree, p) for p in problems[:PROVE])
    raise _no_order(org, problems, proved)


#: Sibling orders ``formable_order`` tries one by one when its search fails (the organisms
#: recruited sequentially, 10 modules or fewer, have at most a few hundred).
EXHAUSTIVE_ORDERS = 5_000


def _orders(org: Organism) -> int:
    count = 1
    for kids in org.children:
        count *= math.factorial(len(kids))
        if count > EXHAUSTIVE_ORDERS:
            break
    return count


def _every_order(org: Organism, checker: Checker) -> tuple[Organism, Formability] | None:
    """The first formable organism among every sibling order of ``org`` (None: none is)."""
    perms = [list(itertools.permutations(kids)) for kids in org.children]
    for choice in itertools.product(*perms):
        cur, _ = relabel(org, [list(c) for c in choice])
        result = checker.check(cur, explained=0)
        if result.formable:
            return cur, result
    return None


def best_order(
    org: Organism, checker: Checker | None = None
) -> tuple[Organism, Formability, list[int]]:
    """The sibling order with the fewest unreachable modules the repair search found (``org``
    itself if it is formable), its check, and its new id -> written id."""
    checker = checker or Checker(org)
    result = checker.check(org)
    best = (org, result, list(range(len(org.modules))))
    if result.formable:
        return best
    tree = _Tree.of(org)
    children = [list(c) for c in org.children]
    constraints: dict[int, set[tuple[int, int]]] = {}
    old_of = best[2]
    stalled = 0
    for _ in range(max(4, min(MAX_ROUNDS, ROUND_MODULES // len(org.modules)))):
        added = False
        for p in result.problems:
            m = old_of[p.module]
            for blocker in p.blockers:
                found = tree.branches(m, old_of[blocker])
                if found is None:
                    continue
                lca, cm, cb = found
                if cb == old_of[blocker] and cm != m:
                    continue  # a sibling of an ancestor: always recruited before m
                if (cm, cb) in constraints.get(lca, set()) or _after(constraints, lca, cm, cb):
                    continue
                constraints.setdefault(lca, set()).add((cm, cb))
                children[lca] = _sorted_children(children[lca], constraints[lca])
                added = True
        if not added:
            break
        cur, old_of = relabel(org, children)
        result = checker.check(cur, explained=REPAIR_EXPLAINED)
        if len(result.problems) < len(best[1].problems):
            best, stalled = (cur, result, old_of), 0
        else:
            stalled += 1
        if result.formable or stalled >= MAX_STALLED:
            break
    return best


def _written(p: Problem, old_of: list[int]) -> Problem:
    """A problem found in a re-ordered organism, in the written ids."""
    occ = None if p.occupied_by is None else old_of[p.occupied_by]
    blockers = tuple(sorted(old_of[b] for b in p.blockers))
    return Problem(old_of[p.module], p.cell, p.approach, blockers, occ)


def _forced(org: Organism, tree: _Tree, m: int) -> set[int]:
    """Modules docked before ``m`` in every sibling order: its ancestors and, above its
    parent, their children (a holder recruits all its sides before passing the token)."""
    out: set[int] = set()
    a = tree.parent[m]
    below = m
    while a >= 0:
        out.add(a)
        if below != m:
            out.update(org.children[a])
        below, a = a, tree.parent[a]
    return out


def _proved(checker: Checker, org: Organism, tree: _Tree, p: Problem) -> bool:
    """Is ``p.module`` unreachable in every order? Shown if it is closed in by the modules
    forced before it, or by those plus a blocker ``b`` while ``b`` is closed in by its own
    forced modules plus ``p.module`` (whichever of the two comes first, the other fails)."""

    def closed(m: int, docked: set[int]) -> bool:
        return not checker.reachable(org, m, docked)

    m = p.module
    forced = _forced(org, tree, m)
    if closed(m, forced):
        return True
    return any(
        closed(m, forced | {b}) and closed(b, _forced(org, tree, b) | {m})
        for b in p.blockers[:EXPLAIN_CANDIDATES]
        if b not in forced
    )


def _no_order(org: Organism, problems: list[Problem], proved: bool) -> NoFormableOrder:
    """One message naming the cells left closed in (ids as written)."""
    first = problems[0]
    cells = ", ".join(f"{p.cell}" for p in problems[:6])
    more = f" and {len(problems) - 6:,} more" if len(problems) > 6 else ""
    head = (
        "no sibling order makes every module reachable"
        if proved
        else "found no sibling order that makes every module reachable (the search is not "
        "exhaustive)"
    )
    one = len(problems) == 1
    why = f"module {first.module} at {first.cell} by {_names(first.blockers)}"
    message = (
        f"{head}: {'the module' if one else 'the modules'} at {cells}{more} "
        f"{'stays' if one else 'stay'} closed in ({why})"
    )
    notes = []
    for p in problems[1:6]:
        span = org.modules[p.module].span
        if span is not None:
            notes.append(
                Note(span, f"module {p.module} at {p.cell}, closed in by {_names(p.blockers)}")
            )
    for b in first.blockers[:4]:
        span = org.modules[b].span
        if span is not None:
            notes.append(Note(span, f"module {b} at {org.modules[b].cell}"))
    return NoFormableOrder(message, org.modules[first.module].span or Span(1, 1), notes=notes)


def _names(ids: tuple[int, ...]) -> str:
    shown = ", ".join(str(i) for i in ids[:4])
    more = f" and {len(ids) - 4:,} more" if len(ids) > 4 else ""
    return ("module " if len(ids) == 1 else "modules ") + shown + more


def depth_and_critical_path(org: Organism, checker: Checker | None = None) -> tuple[int, int]:
    """The tree's depth (dockings from the seed to the deepest module) and the parallel
    critical path (the longest chain of dockings, each after its parent and its holds;
    ``compiler.schedule``): what a DAM run of ``org`` in parallel recruitment takes at
    least, in dockings one after another. The depth when no schedule exists."""
    from shapec.compiler.schedule import parallel_schedule

    if len(org.modules) == 1:
        return 0, 0
    schedule = parallel_schedule(org, checker)
    if not schedule.formable:
        return schedule.depth, schedule.depth
    return schedule.depth, schedule.critical_path
