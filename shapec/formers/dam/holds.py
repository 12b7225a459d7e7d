"""What parallel recruitment waits for: the compiler's holds in the runtime's ids and cells.

The compiler's parallel schedule says, per module, which modules must be docked before the
module's recruitment may start (its ``holds``, in the compiler's token-order ids). The parallel
runtime names modules by their preorder rank in the symbol sequence (what a module computes from
its branch alone), so the holds are translated here once, when the problem is prepared, into
``Holds``: runtime id -> ``(runtime id, lattice cell)`` of every module it waits for. A module
checks a hold by the cell in its organism map (learned from welcome and joined notices), so the
check does not depend on ids that a reconfiguration renumbers. Each module receives the holds
of its own subtree with its branch: the runtime ids of a subtree are one contiguous range.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from graphlib import CycleError, TopologicalSorter

from shapec.compiler.ir import Organism
from shapec.formers.dam.config import DamConfig
from shapec.lattice import Cell

HoldEntry = tuple[int, Cell]  # (runtime module id, its lattice cell)
Holds = dict[int, tuple[HoldEntry, ...]]  # runtime module id -> modules docked first
WireHolds = tuple[tuple[int, tuple[HoldEntry, ...]], ...]  # Holds as a bus message carries it


def recruit_holds(org: Organism, cfg: DamConfig) -> Holds:
    """What a run of ``org`` waits for: the compiler's parallel schedule
    (``shapec.compiler.schedule``, its lane holds too unless ``lane_holds`` is off) when
    ``cfg`` recruits in parallel with ``holds`` on, else nothing."""
    if cfg.recruit_for(len(org)) != "parallel" or not cfg.holds:
        return {}
    from shapec.compiler.schedule import parallel_schedule

    return to_runtime(org, parallel_schedule(org, lanes=cfg.lane_holds).holds)


def runtime_ids(org: Organism) -> list[int]:
    """For each compiler module id, the organism id the parallel runtime gives it: its rank in
    the depth-first preorder the symbol sequence is written in (``Organism.subtree``'s order)."""
    rank = [0] * len(org.modules)
    for k, m in enumerate(org.subtree(0)):
        rank[m] = k
    return rank


def to_runtime(org: Organism, holds: Mapping[int, Sequence[int]]) -> Holds:
    """The compiler's holds (token-order ids) as the runtime's: ids translated, cells attached,
    empty entries dropped. Raises ``ValueError`` for an unknown id and for holds that could
    never all be released (a cycle, e.g. a module holding on itself or on its own subtree)."""
    n = len(org.modules)
    for m, hs in holds.items():
        for h in (m, *hs):
            if not 0 <= h < n:
                raise ValueError(f"hold names module {h}; the organism has {n}")
    _check_releasable(org, holds)
    rank = runtime_ids(org)
    out: Holds = {}
    for m in sorted(holds, key=lambda m: rank[m]):
        hs = sorted(set(holds[m]), key=lambda h: rank[h])
        if hs:
            out[rank[m]] = tuple((rank[h], org.modules[h].cell) for h in hs)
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
    in runtime ids). Without holds it is the tree's depth."""
    rank = runtime_ids(org)
    module_of = {r: m for m, r in enumerate(rank)}
    after: dict[int, list[int]] = {m.id: [] for m in org.modules}
    for m in org.modules[1:]:
        assert m.parent is not None
        after[m.id].append(m.parent)
    for r, hs in holds.items():
        after[module_of[r]].extend(module_of[h] for h, _ in hs)
    finish: dict[int, int] = {}
    for m in TopologicalSorter(after).static_order():
        finish[m] = 1 + max((finish[k] for k in after[m]), default=-1)
    return max(finish.values(), default=0)


def subtree(holds: Mapping[int, tuple[HoldEntry, ...]], first: int, size: int) -> Holds:
    """The holds of the modules with runtime ids ``first`` .. ``first + size - 1`` (a subtree)."""
    return {m: hs for m, hs in holds.items() if first <= m < first + size}


def wire(holds: Mapping[int, tuple[HoldEntry, ...]]) -> WireHolds:
    """Holds as a hashable tuple for a bus message, in id order."""
    return tuple(sorted(holds.items()))
