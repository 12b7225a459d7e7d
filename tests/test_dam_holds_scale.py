"""What the holds prove, kept at run time on big organisms: runs of the parallel runtime's own
rule (a side calls once its module's parent is docked and every hold's cell is on the map)
without physics, in random and adversarial orders, on imported blocks and blobs of hundreds to
1,600 modules. At every docking the module's straight-in approach must be open in the lattice
model and its approach cell must not lie between two docked modules (a one-cell channel)."""

from __future__ import annotations

import functools
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest

from shapec.cli.import_ import imported_source
from shapec.compiler.formability import Checker
from shapec.compiler.ir import Organism
from shapec.compiler.load import compile_text
from shapec.formers.dam.config import DamConfig
from shapec.formers.dam.holds import HoldEntry, binds, recruit_holds, runtime_ids
from shapec.lattice import DIRECTIONS, Cell

PARALLEL = DamConfig(recruit="parallel")


def imported(text: str, name: str) -> Organism:
    """The organism ``shapec import`` writes for a drawing (no ``@``: the seed at the centre)."""
    return compile_text(imported_source(text, Path(f"{name}.txt")), f"{name}.org")


@functools.cache
def block(side: int) -> Organism:
    return imported(("#" * side + "\n") * side, f"block{side}")


def blob(cells: int, seed: int) -> Organism:
    """A random blob: cells added one at a time beside the ones drawn, its one-cell holes
    filled (the import refuses none of them then)."""
    rng = np.random.default_rng(seed)
    got: set[Cell] = {(0, 0)}
    edge = [(0, 0)]
    while len(got) < cells:
        x, y = edge[int(rng.integers(len(edge)))]
        dx, dy = DIRECTIONS[int(rng.integers(4))]
        c = (x + dx, y + dy)
        if c not in got:
            got.add(c)
            edge.append(c)
    x0, x1 = min(c[0] for c in got), max(c[0] for c in got)
    y0, y1 = min(c[1] for c in got), max(c[1] for c in got)
    for x in range(x0, x1 + 1):
        for y in range(y0, y1 + 1):
            if all((x + dx, y + dy) in got for dx, dy in DIRECTIONS):
                got.add((x, y))
    rows = ["".join("#" if (x, y) in got else "." for x in range(x0, x1 + 1))
            for y in range(y1, y0 - 1, -1)]  # fmt: skip
    return imported("\n".join(rows) + "\n", f"blob{seed}")


def channel(org: Organism, m: int, docked: set[Cell]) -> bool:
    """Module ``m``'s approach cell lies between two docked cells across its docking axis."""
    mod = org.modules[m]
    out = (mod.heading + 2) % 4
    ax, ay = mod.cell[0] + DIRECTIONS[out][0], mod.cell[1] + DIRECTIONS[out][1]
    across = (DIRECTIONS[out ^ 1], DIRECTIONS[out ^ 3])
    return all((ax + dx, ay + dy) in docked for dx, dy in across)


#: How a run picks the next docking among the sides that may call: at random, the newest
#: side first (depth first: one branch races ahead), the oldest first (breadth first).
PICKS: dict[str, Callable[[list[int], np.random.Generator], int]] = {
    "random": lambda ready, rng: ready[int(rng.integers(len(ready)))],
    "newest": lambda ready, rng: ready[-1],
    "oldest": lambda ready, rng: ready[0],
}


def run_by_the_runtime_rule(
    org: Organism, pick: str, seed: int, cfg: DamConfig = PARALLEL, engaged_most: int = 0
) -> None:
    """Dock every module by the parallel runtime's rule, in ``pick`` order; assert at each
    docking what the schedule proves. With ``engaged_most`` a side that may call is engaged
    first (its recruit on its way: it docks whatever the map shows by then) and up to that
    many are on their way at once, each docking at a random later step."""
    holds = recruit_holds(org, cfg)
    rank = runtime_ids(org)
    waits = [holds.get(rank[m], ()) for m in range(len(org))]
    checker = Checker(org)
    space, is_open = checker.space, checker.static_open.__getitem__
    rng = np.random.default_rng(seed)
    docked: set[Cell] = {org.modules[0].cell}
    band = {space.index[org.modules[0].cell]}  # the docked cells' search indices

    def free(j: int) -> bool:
        return j not in band

    def reachable(m: int) -> bool:  # Checker.reachable on the band kept up to date
        mod = org.modules[m]
        out = (mod.heading + 2) % 4
        dx, dy = DIRECTIONS[out]
        a = space.index[(mod.cell[0] + dx, mod.cell[1] + dy)]
        j, last = a, -1
        while j >= 0 and free(j):  # straight out to open space: the common case, at once
            last, j = j, space.nb[4 * j + out]
        if j < 0 and last >= 0 and space.far[4 * last + out] == space.OPEN:
            return True
        return free(a) and space.search((a, out % 2), free, is_open)[0]

    ready = list(org.children[0])  # sides whose parent is docked, in calling order
    engaged: list[int] = []  # sides whose recruit is on its way
    count = 1
    while ready or engaged:
        callable_ = [m for m in ready if not any(binds(w, docked.__contains__) for w in waits[m])]
        assert callable_ or engaged, f"every side held: {sorted(ready)[:8]}"
        if callable_ and len(engaged) < engaged_most:
            m = PICKS[pick](callable_, rng)
            ready.remove(m)
            engaged.append(m)
            if rng.random() < 0.5:
                continue
        if engaged_most:
            m = engaged.pop(int(rng.integers(len(engaged))))
        else:
            m = PICKS[pick](callable_, rng)
            ready.remove(m)
        assert reachable(m), f"module {m} closed in ({pick})"
        assert not channel(org, m, docked), f"module {m}'s approach cell is a channel ({pick})"
        docked.add(org.modules[m].cell)
        band.add(space.index[org.modules[m].cell])
        ready.extend(org.children[m])
        count += 1
    assert count == len(org)


@pytest.mark.parametrize("pick", sorted(PICKS))
def test_a_40_by_40_block_keeps_its_holds_in_any_order(pick: str) -> None:
    run_by_the_runtime_rule(block(40), pick, seed=0)


@pytest.mark.parametrize("seed, pick", [(0, "random"), (1, "newest"), (2, "oldest")])
def test_blobs_keep_their_holds_in_any_order(seed: int, pick: str) -> None:
    run_by_the_runtime_rule(blob(500, seed), pick, seed)


LANE_PAIRS = DamConfig(recruit="parallel", lane_pairs=True)


@pytest.mark.parametrize("pick", ["random", "newest"])
def test_lane_pairs_keep_theirs_too(pick: str) -> None:
    run_by_the_runtime_rule(block(40), pick, seed=3, cfg=LANE_PAIRS)


@pytest.mark.parametrize("org_of, pick", [(lambda: block(40), "random"),
                                          (lambda: blob(500, 4), "newest"),
                                          (lambda: blob(500, 5), "oldest")])  # fmt: skip
def test_lane_pairs_hold_with_recruits_on_their_way(
    org_of: Callable[[], Organism], pick: str
) -> None:
    """A side engaged while its lane pair did not bind docks even if the pair binds by then
    (the runtime never holds an engaged side again): the other side must be the one held."""
    run_by_the_runtime_rule(org_of(), pick, seed=7, cfg=LANE_PAIRS, engaged_most=40)


def test_the_fixed_lane_holds_hold_with_recruits_on_their_way() -> None:
    run_by_the_runtime_rule(block(40), "random", seed=8, engaged_most=40)


def kept_out(org: Organism, waits: list[tuple[HoldEntry, ...]], stalled: Cell) -> int:
    """Modules that never dock when the side of the module at ``stalled`` never gets a recruit
    and every other side that may call docks (the runtime's rule, ``waits`` by module)."""
    docked = {org.modules[0].cell}
    ready = [m for m in org.children[0] if org.modules[m].cell != stalled]
    while True:
        go = [m for m in ready if not any(binds(w, docked.__contains__) for w in waits[m])]
        if not go:
            return len(org) - len(docked)
        for m in go:
            ready.remove(m)
            docked.add(org.modules[m].cell)
            ready.extend(k for k in org.children[m] if org.modules[k].cell != stalled)


def test_a_stalled_side_holds_back_its_neighbours_not_a_chain() -> None:
    """A block's lane holds as the schedule fixes them chain each row to the one before it:
    one side that never gets a recruit holds back a wedge of rows beyond it, besides its own
    subtree. As lane pairs it holds back fewer, at most one row's length (the block's side)."""
    org, side = block(30), 30
    size = [1] * len(org)
    for m in reversed(range(len(org))):
        size[m] += sum(size[k] for k in org.children[m])
    rank = runtime_ids(org)
    fixed, pairs = (recruit_holds(org, cfg) for cfg in (PARALLEL, LANE_PAIRS))
    fixed_waits = [fixed.get(rank[m], ()) for m in range(len(org))]
    pair_waits = [pairs.get(rank[m], ()) for m in range(len(org))]
    chained, paired = [], []
    for mod in org.modules[1::11]:
        chained.append(kept_out(org, fixed_waits, mod.cell) - size[mod.id])
        paired.append(kept_out(org, pair_waits, mod.cell) - size[mod.id])
    assert max(paired) <= side < 2 * side < max(chained)
    assert sum(paired) * 3 < sum(chained)
