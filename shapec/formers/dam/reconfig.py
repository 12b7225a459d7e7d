"""Which modules stay in a reconfiguration: the largest common rooted subtree.

Both organisms share the seed (same place, same orientation). A module of the source stays
exactly when its whole chain of (parent, side) from the seed also exists in the target: then it
already sits in the target's cell with the target's heading and the right parent, so nothing
about it has to move. That set is closed towards the seed (a kept module's parent is kept) and
is the largest such set, found by walking both trees together from the seed. Everything else in
the source leaves through Disassembly, leaves first.
"""

from __future__ import annotations

from shapec.compiler.ir import Organism


def common_subtree(source: Organism, target: Organism) -> dict[int, int]:
    """Map source module id -> target module id for the modules that stay (the seed included)."""
    kept = {0: 0}
    stack = [(0, 0)]
    while stack:
        s, t = stack.pop()
        t_children = {target.modules[c].side: c for c in target.children[t]}
        for c in source.children[s]:
            side = source.modules[c].side
            if side in t_children:
                kept[c] = t_children[side]
                stack.append((c, t_children[side]))
    return kept
