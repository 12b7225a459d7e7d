"""DAM lowerings of an Organism: the token plan list, edited plans, and the symbol sequence.

Two recruitment encodings travel with the robots:

* the thesis' plan list: ``(recruiter id, side)`` pairs in recruitment order; a recruiter
  receives with the token only the part of the plan for its own subtree ("edited plan");
* Liu and Winfield's symbol sequence: a depth-first walk writes one symbol per edge entering a
  child (parent side; a child's M is written B) and a pairing zero when leaving it. A docked
  robot drops its own first symbol and matching zero and splits the rest into top-level
  branches, one per side to recruit on, each handed to the child recruited there.
"""

from __future__ import annotations

from shapec.compiler.ir import Organism
from shapec.lattice import Cell, child_pose

PlanEntry = tuple[int, str]
ZERO = "0"
MODULE_TYPE = "K"  # one module type; Liu and Winfield's symbols name (type, side) pairs


def plan_list(org: Organism) -> list[PlanEntry]:
    """The ordered recruitment list: entry i recruits module i + 1."""
    return [(m.parent, m.side) for m in org.modules[1:]]  # type: ignore[misc]


def edited_plan_slices(org: Organism) -> list[tuple[int, int]]:
    """For each module, the slice ``plan[a:b]`` it receives with the token (its edited plan).

    The token visits modules in depth-first preorder and each holder recruits all its sides
    before passing it on, so the entries whose recruiter lies in a module's subtree are
    contiguous in the plan list: one slice per module, computed in linear time.
    """
    n = len(org.modules)
    order: list[int] = []  # token order (preorder)
    stack = [0]
    while stack:
        k = stack.pop()
        order.append(k)
        stack.extend(reversed(org.children[k]))
    pos = [0] * n
    for i, k in enumerate(order):
        pos[k] = i
    size = [1] * n
    for k in reversed(order):
        parent = org.modules[k].parent
        if parent is not None:
            size[parent] += size[k]
    offset = [0] * (n + 1)  # plan entries recruited by the first i token holders
    for i, k in enumerate(order):
        offset[i + 1] = offset[i] + len(org.children[k])
    return [(offset[pos[m]], offset[pos[m] + size[m]]) for m in range(n)]


def edited_plans(org: Organism) -> list[list[PlanEntry]]:
    """For each module, the plan entries it receives: those whose recruiter is in its subtree."""
    plan = plan_list(org)
    return [plan[a:b] for a, b in edited_plan_slices(org)]


def _edge_letter(side: str) -> str:
    return "B" if side == "M" else side


def sequence(org: Organism) -> list[str]:
    """The symbol sequence in side letters, e.g. ``['B', 'B', 'R', '0', ...]``."""
    out: list[str] = []
    # Iterative DFS: ("enter", id) writes the edge symbol, ("leave", id) the pairing zero.
    stack: list[tuple[bool, int]] = [(True, c) for c in reversed(org.children[0])]
    while stack:
        entering, mid = stack.pop()
        if not entering:
            out.append(ZERO)
            continue
        out.append(_edge_letter(org.modules[mid].side or "F"))
        stack.append((False, mid))
        stack.extend((True, c) for c in reversed(org.children[mid]))
    return out


def symbol(letter: str) -> str:
    """The 4-character symbol of a side letter: parent type, parent side, child type, ``F``."""
    return "0000" if letter == ZERO else f"{MODULE_TYPE}{letter}{MODULE_TYPE}F"


def symbols(seq: list[str]) -> list[str]:
    return [symbol(s) for s in seq]


def split_branches(seq: list[str]) -> list[list[str]]:
    """Split a sequence at its top-level pairs: each branch is a symbol ... its matching zero."""
    branches: list[list[str]] = []
    depth, start = 0, 0
    for i, s in enumerate(seq):
        depth += -1 if s == ZERO else 1
        if depth < 0:
            raise ValueError(f"unpaired zero at position {i}")
        if depth == 0:
            branches.append(seq[start : i + 1])
            start = i + 1
    if depth != 0:
        raise ValueError("sequence ends inside a branch")
    return branches


def received_sequences(org: Organism) -> list[list[str]]:
    """What each module receives: the whole sequence for the seed, its branch for others."""
    seq = sequence(org)
    out: list[list[str]] = [[] for _ in org.modules]
    out[0] = seq
    for m in org.modules:
        inner = out[m.id] if m.id == 0 else out[m.id][1:-1]
        for child, branch in zip(org.children[m.id], split_branches(inner), strict=True):
            out[child] = branch
    return out


def module_branches(org: Organism) -> list[list[list[str]]]:
    """For each module, the branches it splits its received sequence into (one per child)."""
    rec = received_sequences(org)
    return [split_branches(rec[0])] + [split_branches(r[1:-1]) for r in rec[1:]]


def decode(seq: list[str]) -> list[Cell]:
    """Rebuild the lattice cells a symbol sequence describes, in walk order.

    A non-seed module's letters L, B, R name its left, back (M) and right; the seed's letters
    name its F, R, B, L. Used to check that the sequence and the goal cluster agree.
    """
    cells: list[Cell] = [(0, 0)]
    poses: list[tuple[Cell, int]] = [((0, 0), 0)]
    stack: list[int] = [0]
    for s in seq:
        if s == ZERO:
            stack.pop()
            if not stack:
                raise ValueError("unpaired zero")
            continue
        cell, heading = poses[stack[-1]]
        side = s if len(stack) == 1 else ("M" if s == "B" else s)
        new = child_pose(cell, heading, side)
        poses.append(new)
        cells.append(new[0])
        stack.append(len(poses) - 1)
    if len(stack) != 1:
        raise ValueError("sequence ends inside a branch")
    return cells
