"""What parallel recruitment waits for: the compiler's holds in the runtime's ids and cells.

The compiler's parallel schedule says, per module, which modules must be docked before the
module's recruitment may start (its ``holds``, in the compiler's token-order ids). The parallel
runtime names modules by their preorder rank in the symbol sequence (what a module computes from
its branch alone), so the holds are translated here once, when the problem is prepared, into
``Holds``: runtime id -> ``(runtime id, lattice cell)`` of every module it waits for. A module
checks a hold by the cell in its organism map (learned from welcome and joined notices), so the
check does not depend on ids that a reconfiguration renumbers. Each module receives the holds
of its own subtree with its branch: the runtime ids of a subtree are one contiguous range.

A *lane pair* (``--param lane_pairs=on``; ``shapec.compiler.schedule._lane_waits``) is an
entry ``(runtime id, cell, other cell)``: wait for that module only while a module is docked
at the other cell (the parent of the lane's other side, which may then dock first).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from graphlib import CycleError, TopologicalSorter

from shapec.compiler.ir import Organism
from shapec.formers.dam.config import DamConfig
from shapec.lattice import Cell

#: (runtime module id, its lattice cell), or for a lane pair (id, cell, the cell whose module
#: being docked makes the wait bind)
HoldEntry = tuple[int, Cell] | tuple[int, Cell, Cell]
Holds = dict[int, tuple[HoldEntry, ...]]  # runtime module id -> modules docked first
WireHolds = tuple[tuple[int, tuple[HoldEntry, ...]], ...]  # Holds as a bus message carries it


def recruit_holds(org: Organism, cfg: DamConfig) -> Holds:
    """What a run of ``org`` waits for: the compiler's parallel schedule
    (``shapec.compiler.schedule``, its lane holds too unless ``lane_holds`` is off) when
    ``cfg`` recruits in parallel with ``holds`` on, else nothing."""
    if cfg.recruit_for(len(org)) != "parallel" or not cfg.holds:
        return {}
    from shapec.compiler.schedule import parallel_schedule

    sched = parallel_schedule(org, lanes=cfg.lane_holds, pairs=cfg.lane_holds and cfg.lane_pairs)
    return to_runtime(org, sched.holds, sched.lanes)


def runtime_ids(org: Organism) -> list[int]:
    """For each compiler module id, the organism id the parallel runtime gives it: its rank in
    the depth-first preorder the symbol sequence is written in (``Organism.subtree``'s order)."""
    rank = [0] * len(org.modules)
    for k, m in enumerate(org.subtree(0)):
        rank[m] = k
    return rank


def to_runtime(
    org: Organism,
    holds: Mapping[int, Sequence[int]],
    lanes: Mapping[int, Sequence[tuple[int, int]]] | None = None,
) -> Holds:
    """The compiler's holds (token-order ids) and lane pairs (module -> ``(module, other)``)
    as the runtime's: ids translated, cells attached, empty entries dropped. Raises
    ``ValueError`` for an unknown id and for holds that could never all be released (a cycle,
    e.g. a module holding on itself or on its own subtree; a lane pair counts as a hold)."""
    n = len(org.modules)
    lanes = lanes or {}
    for m, hs in [*holds.items(), *((m, [k for p in ps for k in p]) for m, ps in lanes.items())]:
        for h in (m, *hs):
            if not 0 <= h < n:
                raise ValueError(f"hold names module {h}; the organism has {n}")
    _check_releasable(org, {m: [*holds.get(m, ()), *(k for k, _ in lanes.get(m, ()))]
                            for m in {*holds, *lanes}})  # fmt: skip
    rank = runtime_ids(org)
    cell = [mod.cell for mod in org.modules]
    out: Holds = {}
    for m in sorted({*holds, *lanes}, key=lambda m: rank[m]):
        hs = sorted(set(holds.get(m, ())), key=lambda h: rank[h])
        entries: list[HoldEntry] = [(rank[h], cell[h]) for h in hs]
        pairs = sorted(set(lanes.get(m, ())), key=lambda p: (rank[p[0]], rank[p[1]]))
        entries += [(rank[k], cell[k], cell[q]) for k, q in pairs if k not in hs]
        if entries:
            out[rank[m]] = tuple(entries)
    return out


def _check_releasable(org: Organism, holds: Mapping[int, Sequence[int]]) -> None:
    """Every module's recruitment can start: a module starts after its parent is docked and its
    holds are; those "after" edges must not form a cycle."""
    after: dict[int, list[int]] = {m.id: [] for m in org.modules}  # what is docked before m starts
    for m in org.modules[1:]:
        assert m.parent is not None
        after[m.id].append(m.parent)
    for m, hs in holds.items():
        after[m].extend(hs)
    try:
        TopologicalSorter(after).prepare()
    except CycleError as err:
        raise ValueError(f"holds wait in a cycle through module {err.args[1][0]}") from None


def critical_path(org: Organism, holds: Mapping[int, Sequence[HoldEntry]]) -> int:
    """Dockings on the longest chain a parallel run of ``org`` must go through one after
    another: each module docks after its parent and after every module it holds on (``holds``
    in runtime ids; a lane pair's module too, as if it bound). Without holds it is the tree's
    depth."""
    rank = runtime_ids(org)
    module_of = {r: m for m, r in enumerate(rank)}
    after: dict[int, list[int]] = {m.id: [] for m in org.modules}
    for m in org.modules[1:]:
        assert m.parent is not None
        after[m.id].append(m.parent)
    for r, hs in holds.items():  # a lane pair counts: at worst it binds
        after[module_of[r]].extend(module_of[h[0]] for h in hs)
    finish: dict[int, int] = {}
    for m in TopologicalSorter(after).static_order():
        finish[m] = 1 + max((finish[k] for k in after[m]), default=-1)
    return max(finish.values(), default=0)


def binds(entry: HoldEntry, on_map: Callable[[Cell], bool]) -> bool:
    """Does the hold ``entry`` keep its side waiting, ``on_map(cell)`` telling which cells'
    modules are docked? A hold while its module is not; a lane pair only while the other
    cell's module is docked too."""
    if on_map(entry[1]):
        return False
    return len(entry) == 2 or on_map(entry[-1])


def subtree(holds: Mapping[int, tuple[HoldEntry, ...]], first: int, size: int) -> Holds:
    """The holds of the modules with runtime ids ``first`` .. ``first + size - 1`` (a subtree)."""
    return {m: hs for m, hs in holds.items() if first <= m < first + size}


def wire(holds: Mapping[int, tuple[HoldEntry, ...]]) -> WireHolds:
    """Holds as a hashable tuple for a bus message, in id order."""
    return tuple(sorted(holds.items()))
