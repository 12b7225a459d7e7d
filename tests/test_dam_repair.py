"""Self-repair (``--fault drop=K``): modules lose their docking units, the organism refills."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import pytest

from shapec.compiler.ir import Organism
from shapec.errors import OptionError
from shapec.formers.base import FormResult
from shapec.formers.dam.faults import parse_faults


def test_drop_parses_and_counts():
    spec = parse_faults(["drop=3", "drop_by=20"])
    assert spec.active and spec.drop == 3 and spec.drop_by == 20.0
    with pytest.raises(OptionError, match="fault drop"):
        parse_faults(["drop=1.5"])


def test_cross_refills_two_vacancies(form_dam: Callable[..., FormResult]):
    result = form_dam("cross", 0, faults=["drop=2"])
    s = result.statistics
    assert result.formed, result.message
    assert s["repairs"] == 2 and s["repair_time_s"] > 0
    left = s["repair_cut_off_modules"] + s["repair_blocking_modules"]
    assert left == sum(1 for e in result.native.trace.events if e.kind in ("cut_off", "blocking"))
    assert len(s["fault_counts"]["dropped_modules"]) == 2
    kinds = [e.kind for e in result.native.trace.events]
    assert kinds.count("dropped") == kinds.count("vacancy") == kinds.count("repaired") == 2
    # the robots that dropped drove off: they are not in the organism at the end
    assert not set(s["fault_counts"]["dropped_modules"]) & set(result.native.docked_robots)


def test_same_seed_same_repairs(form_dam: Callable[..., FormResult]):
    a = form_dam("cross", 1, faults=["drop=1", "drop_by=30"]).statistics
    b = form_dam("cross", 1, faults=["drop=1", "drop_by=30"]).statistics
    assert a["fault_counts"] == b["fault_counts"] and a["sim_time_s"] == b["sim_time_s"]


def test_drop_larger_than_the_organism_is_refused(form_dam: Callable[..., FormResult]):
    with pytest.raises(OptionError, match="drop=7 is more than the 6 modules"):
        form_dam("cross", 0, faults=["drop=7"])


def test_drops_after_formation_keep_the_run_going(form_dam: Callable[..., FormResult]):
    """A drop after the organism first stood: the run ends only once the cell is refilled
    (not in the tick of the drop, before the seed has heard of it)."""
    after = 0
    for seed in (0, 1, 2):
        result = form_dam("cross", seed, faults=["drop=2", "drop_by=300"])
        s = result.statistics
        assert result.formed and s["repairs"] == 2, (seed, s["problems"])
        events = result.native.trace.events
        first = min(e.time for e in events if e.kind == "finished")
        after += any(e.kind == "dropped" and e.time > first for e in events)
    assert after  # at least one of these drops came after the first formation


# ---------------------------------------------------------------- beyond leaves
NOTCH = """organism notch "A cell whose approach a later branch closes"

seed {
  F: module  # (0, 1): its approach cell (0, 2) is docked last
  R: module { R: module { M: module { R: module } } }  # (1, 0) (1, 1) (1, 2) (0, 2)
}
"""


def _run_forced(
    org: Organism, cell: tuple[int, int], seed: int = 0, recruit: str = "auto"
) -> tuple[Any, Any]:
    from shapec.formers.dam.config import DamConfig
    from shapec.formers.dam.faults import parse_faults
    from shapec.formers.dam.harness import drop_at

    cfg = DamConfig(recruit=recruit)
    harness = drop_at(cell)(org, cfg, seed, faults=parse_faults(["drop=1", "drop_by=1"]))
    return harness, harness.run()


@pytest.mark.parametrize("recruit", ["sequential", "parallel"])
def test_a_closed_vacancy_takes_the_blocking_part_off_and_grows_it_again(recruit: str):
    """The module at (0, 1) drops after formation: its approach cell (0, 2) holds the last
    module, so the seed has that module leave, the vacancy is filled, then (0, 2) again."""
    from shapec.compiler.load import compile_text
    from shapec.formers.dam.validate import validate

    harness, result = _run_forced(compile_text(NOTCH), (0, 1), recruit=recruit)
    assert result.status == "formed" and validate(result).valid
    assert len(result.repairs) == 1 and result.repair_left == (0, 1)
    events = harness.events
    kinds = [e.kind for e in events]
    assert kinds.count("dismantle") == 1 and kinds.count("blocking") == 1
    dropped = next(e.robot for e in events if e.kind == "dropped")
    blocker = next(e.robot for e in events if e.kind == "blocking")
    left = {e.robot: e.time for e in events if e.kind == "undocked"}
    # the dropped module was shut in: it drove off only after the blocking module had left
    assert left[blocker] < left[dropped]
    joined = [e for e in events if e.kind == "docked" and e.time > left[dropped]]
    assert [e.text.split()[-1] for e in joined] == ["1", "5"]  # the vacancy, then (0, 2)


def test_a_module_with_a_subtree_drops_and_the_subtree_is_grown_again(
    example: Callable[[str], Organism],
):
    """Cross: the east arm's first module (1, 0) drops; the one below it is cut off from the
    bus, leaves, and the arm is grown again from the seed's plan."""
    from shapec.formers.dam.validate import validate

    harness, result = _run_forced(example("cross"), (1, 0))
    assert result.status == "formed" and validate(result).valid
    assert len(result.repairs) == 1 and result.repair_left == (1, 0)
    kinds = [e.kind for e in harness.events]
    assert kinds.count("cut_off") == 1 and "dismantle" not in kinds


def test_the_seed_finds_the_blocking_part_on_its_map():
    from shapec.compiler.dam import plan_list
    from shapec.compiler.load import compile_text
    from shapec.formers.dam.closure import Decision, decide
    from shapec.formers.dam.subtrees import plan_nodes

    org = compile_text(NOTCH)
    tree = plan_nodes(0, (0, 0), 0, 0, tuple(plan_list(org)))
    cells = {m.cell: m.id for m in org.modules if m.id != 1}
    d = decide(tree, cells, [1], 0)
    assert d.feasible and d.roots == (5,) and d.removed == (5,)
    # module 5 lost instead: nothing closes it in
    cells = {m.cell: m.id for m in org.modules if m.id != 5}
    open_way = decide(tree, cells, [5], 4)
    assert open_way.feasible and not open_way.roots
    assert (-1, 2) in open_way.watch  # a module docking on the way in makes the seed look again
    assert isinstance(open_way, Decision)


def test_a_module_knows_the_subtree_on_each_side(example: Callable[[str], Organism]):
    """From its plan part (sequential) or branch (parallel) alone, as growth handed them."""
    from shapec.compiler.dam import plan_list, sequence
    from shapec.formers.dam.holds import runtime_ids
    from shapec.formers.dam.subtrees import Subtrees, below, branch_nodes, plan_nodes

    org = example("lizard")
    by_plan = plan_nodes(0, (0, 0), 0, 0, tuple(plan_list(org)))
    assert {k: n.cell for k, n in by_plan.items()} == {m.id: m.cell for m in org.modules}
    rank = runtime_ids(org)
    by_branch = branch_nodes(0, (0, 0), 0, list(sequence(org)), seed=True)
    assert {k: n.cell for k, n in by_branch.items()} == {rank[m.id]: m.cell for m in org.modules}

    seed = Subtrees()
    seed.org_id, seed.cell, seed.heading, seed.parent = 0, (0, 0), 0, None
    seed.plan_start, seed.plan, seed.branch, seed.holds = 0, tuple(plan_list(org)), (), {}
    back = org.children[0][1]  # the seed's B side: the back, the hind legs and the tail
    part = seed.part(2)
    assert part is not None and part.root == back
    assert sorted(part.nodes) == sorted(org.subtree(back))
    assert [c for c, _ in part.cells()] == [org.modules[m].cell for m in sorted(org.subtree(back))]
    assert below(by_plan, back) == sorted(org.subtree(back))
    seed.plan, seed.branch = (), tuple(sequence(org))  # grown in parallel instead
    part = seed.part(2)
    assert part is not None and part.root == rank[back] and part.branch[0] == "B"
    assert sorted(c for c, _ in part.cells()) == sorted(org.modules[m].cell
                                                        for m in org.subtree(back))  # fmt: skip
