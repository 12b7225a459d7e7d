"""The Organism IR layout and its DAM / A* lowerings on hand-built trees (no DSL involved)."""

from __future__ import annotations

import pytest

from shapec.compiler import dam, goal
from shapec.compiler.ir import build
from shapec.dsl.tree import TreeNode
from shapec.errors import SourceError, Span
from shapec.lattice import MAX_MODULES, child_pose


def leaf() -> TreeNode:
    return TreeNode()


def node(*children: tuple[str, TreeNode]) -> TreeNode:
    return TreeNode(tuple(children))


def design_cross():
    """A 7-module cross with the seed at the top of the long bar."""
    centre = node(("R", leaf()), ("M", node(("M", leaf()))), ("L", leaf()))
    return build("cross", node(("B", node(("M", centre)))))


def test_child_pose_follows_design_conventions() -> None:
    # The seed faces north; its R neighbour is east and faces west (towards the seed).
    assert child_pose((0, 0), 0, "R") == ((1, 0), 3)
    assert child_pose((0, 0), 0, "F") == ((0, 1), 2)
    # A child's M continues away from its parent: an east-going chain stays on y = 0.
    cell, heading = child_pose((1, 0), 3, "M")
    assert (cell, heading) == ((2, 0), 3)
    # Its L is to its own left: facing west, left is south.
    assert child_pose((1, 0), 3, "L") == ((1, -1), 0)


def test_ids_follow_the_token_order() -> None:
    org = build("t", node(("B", node(("M", leaf()))), ("R", leaf())))
    # The seed recruits B then R, then hands the token to B's module, which recruits its M.
    assert [(m.id, m.parent, m.side) for m in org.modules] == [
        (0, None, None),
        (1, 0, "B"),
        (2, 0, "R"),
        (3, 1, "M"),
    ]
    assert org.children == ((1, 2), (3,), (), ())


def test_design_sequence_and_symbols() -> None:
    org = design_cross()
    seq = dam.sequence(org)
    assert " ".join(seq) == "B B R 0 B B 0 0 L 0 0 0"
    assert "".join(dam.symbols(seq)).startswith("KBKFKBKFKRKF0000")
    assert sorted(dam.decode(seq)) == sorted(org.cells())


def test_branches_each_module_splits() -> None:
    org = design_cross()
    branches = dam.module_branches(org)
    assert branches[0] == [dam.sequence(org)]
    centre = 2
    assert [" ".join(b) for b in branches[centre]] == ["R 0", "B B 0 0", "L 0"]
    assert all(len(branches[m]) == len(org.children[m]) for m in range(len(org)))


def test_plan_list_and_edited_plans() -> None:
    org = design_cross()
    plan = dam.plan_list(org)
    assert plan == [(0, "B"), (1, "M"), (2, "R"), (2, "M"), (2, "L"), (4, "M")]
    edited = dam.edited_plans(org)
    assert edited[0] == plan
    assert edited[2] == [(2, "R"), (2, "M"), (2, "L"), (4, "M")]
    assert edited[3] == [] and edited[4] == [(4, "M")]
    # Brute force: a module receives exactly the entries recruited inside its subtree.
    for m in range(len(org)):
        inside = set(org.subtree(m))
        assert edited[m] == [e for e in plan if e[0] in inside]


def test_overlap_is_an_error_pointing_at_both() -> None:
    a, b = Span(2, 3), Span(5, 7)
    ring = node(("L", node(("L", TreeNode(span=b)))))  # north, east, then south onto (1, 0)
    tree = TreeNode((("R", TreeNode(span=a)), ("F", ring)))
    with pytest.raises(SourceError) as info:
        build("ring", tree)
    err = info.value
    assert "two modules in lattice cell (1, 0)" in err.message
    assert err.span == b and err.notes[0].span == a


@pytest.mark.parametrize(
    ("tree", "words"),
    [
        (node(("M", leaf())), "does not exist on the seed"),
        (node(("R", node(("F", leaf())))), "does not exist on a non-seed module"),
        (node(("R", leaf()), ("R", leaf())), "used twice"),
    ],
)
def test_side_errors(tree: TreeNode, words: str) -> None:
    with pytest.raises(SourceError, match=words):
        build("bad", tree)


def test_size_cap(monkeypatch: pytest.MonkeyPatch) -> None:
    import shapec.compiler.ir as ir

    monkeypatch.setattr(ir, "MAX_MODULES", 3)
    with pytest.raises(SourceError, match="size cap"):
        build("big", node(("F", leaf()), ("R", leaf()), ("B", leaf())))
    assert MAX_MODULES == 100_000


def test_cluster_placement_rotates_about_the_seed() -> None:
    org = build("l", node(("R", node(("M", leaf())))))
    cells = goal.goal_cluster(org)
    assert cells == [(0, 0), (1, 0), (2, 0)]
    assert goal.place(cells, (10, 5), 90) == [(10, 5), (10, 6), (10, 7)]
    assert goal.place(cells, (0, 0), 180) == [(0, 0), (-1, 0), (-2, 0)]
    with pytest.raises(ValueError):
        goal.rotate((1, 0), 45)
