"""The parts of an organism a module can re-grow, read from what it was given to grow.

A module that held the sequential token keeps its edited plan (its subtree's entries); one
that grew in parallel keeps its symbol-sequence branch and its subtree's holds. From them alone
it knows, for each of its sides, the subtree that hangs there: the child's organism id, its
cell and heading, the cells of every module below it, and what the child must be handed to grow
it again (``Part``: the token's plan part, or the branch and its holds). The seed was given the
whole organism, so it knows the whole tree (``tree``). Self-repair
(``shapec.formers.dam.repair``) re-grows a lost or dismantled subtree from its ``Part``.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from shapec.compiler.dam import ZERO, split_branches
from shapec.formers.dam.holds import Holds, subtree
from shapec.lattice import SIDE_INDEX, Cell, Heading, child_pose

PlanEntry = tuple[int, str]


@dataclass(frozen=True)
class Node:
    """One module of a known tree: its cell, heading, parent's organism id and side letter."""

    cell: Cell
    heading: Heading
    parent: int | None
    letter: str = ""


@dataclass(frozen=True)
class Part:
    """The subtree on one side of a module: what its root needs to grow it again."""

    root: int  # the root's organism id
    side: int  # the parent's side it docks to
    letter: str  # that side's plan letter
    nodes: dict[int, Node] = field(default_factory=dict)  # org id -> node, the root first
    plan_start: int = 0  # sequential: the global index of the plan part's first entry
    plan: tuple[PlanEntry, ...] = ()  # sequential: the plan part the root's token carries
    branch: tuple[str, ...] = ()  # parallel: the root's branch (its side letter ... zero)
    holds: Holds = field(default_factory=dict)  # parallel: the holds of the part

    @property
    def size(self) -> int:
        return len(self.nodes)

    def cells(self) -> tuple[tuple[Cell, int], ...]:
        """(cell, organism id) of every module of the part, in growth order (the root first)."""
        return tuple((n.cell, org) for org, n in sorted(self.nodes.items()))


def plan_nodes(
    root: int, cell: Cell, heading: Heading, start: int, plan: tuple[PlanEntry, ...]
) -> dict[int, Node]:
    """The modules a plan part grows below ``root`` (at ``cell``, ``heading``): entry j of the
    part recruits module ``start + j + 1`` (the plan list's numbering)."""
    nodes = {root: Node(cell, heading, None)}
    for j, (recruiter, letter) in enumerate(plan):
        parent = nodes.get(recruiter)
        if parent is None:  # not below the root: not part of this plan part
            continue
        c, h = child_pose(parent.cell, parent.heading, letter)
        nodes[start + j + 1] = Node(c, h, recruiter, letter)
    return nodes


def branch_nodes(
    root: int, cell: Cell, heading: Heading, inner: list[str], seed: bool = False
) -> dict[int, Node]:
    """The modules a symbol-sequence branch grows below ``root``: ``inner`` is the root's
    received sequence without its own symbol and zero (the seed's whole sequence); a child's
    id is the root's plus one plus the modules written before it (preorder ranks)."""
    nodes = {root: Node(cell, heading, None)}
    stack = [(root, cell, heading, inner, seed)]
    while stack:
        org, c, h, seq, is_seed = stack.pop()
        pos = 0
        for sub in split_branches(seq):
            letter = "M" if not is_seed and sub[0] == "B" else sub[0]
            new_org = org + 1 + sum(1 for s in seq[:pos] if s != ZERO)
            pos += len(sub)
            cc, ch = child_pose(c, h, letter)
            nodes[new_org] = Node(cc, ch, org, letter)
            stack.append((new_org, cc, ch, list(sub[1:-1]), False))
    return nodes


class Subtrees:
    """The part of a ``ModuleBrain`` that reads its subtrees from its plan or branch (the
    fields are the brain's)."""

    org_id: int
    cell: Cell
    heading: int
    parent: int | None
    plan_start: int
    plan: tuple[PlanEntry, ...]
    branch: tuple[str, ...]
    holds: Holds

    def tree(self) -> dict[int, Node]:
        """Every module this module was given to grow (the seed: the whole organism)."""
        if self.branch:
            inner = list(self.branch) if self.parent is None else list(self.branch[1:-1])
            return branch_nodes(self.org_id, self.cell, self.heading, inner, self.parent is None)
        return plan_nodes(self.org_id, self.cell, self.heading, self.plan_start, self.plan)

    def part(self, side: int) -> Part | None:
        """The subtree this module grew on its own ``side`` (None: it knows no plan for it)."""
        if self.branch:
            return self._branch_part(side)
        n_own = 0
        for entry in self.plan:
            if entry[0] != self.org_id:
                break
            n_own += 1
        k = n_own
        for j in range(n_own):
            child, letter = self.plan_start + j + 1, self.plan[j][1]
            members, first = {child}, k
            while k < len(self.plan) and self.plan[k][0] in members:
                members.add(self.plan_start + k + 1)
                k += 1
            if SIDE_INDEX[letter] != side:
                continue
            plan = tuple(self.plan[first:k])
            cell, heading = child_pose(self.cell, self.heading, letter)
            nodes = plan_nodes(child, cell, heading, self.plan_start + first, plan)
            return Part(child, side, letter, nodes, self.plan_start + first, plan)
        return None

    def _branch_part(self, side: int) -> Part | None:
        inner = list(self.branch) if self.parent is None else list(self.branch[1:-1])
        pos = 0
        for sub in split_branches(inner):
            letter = "M" if self.parent is not None and sub[0] == "B" else sub[0]
            new_org = self.org_id + 1 + sum(1 for s in inner[:pos] if s != ZERO)
            pos += len(sub)
            if SIDE_INDEX[letter] != side:
                continue
            cell, heading = child_pose(self.cell, self.heading, letter)
            nodes = branch_nodes(new_org, cell, heading, list(sub[1:-1]))
            holds = subtree(self.holds, new_org, len(nodes))
            return Part(new_org, side, letter, nodes, branch=tuple(sub), holds=holds)
        return None


def below(nodes: dict[int, Node], root: int) -> list[int]:
    """``root`` and every module under it in ``nodes`` (a tree with parent links), by id."""
    kids: dict[int, list[int]] = {}
    for org, n in nodes.items():
        if n.parent is not None:
            kids.setdefault(n.parent, []).append(org)
    out, stack = [], [root]
    while stack:
        m = stack.pop()
        out.append(m)
        stack.extend(kids.get(m, ()))
    return sorted(out)


