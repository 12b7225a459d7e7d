"""Where the organism relays a call that nobody answers: the mouth of the calling side's pocket.

A recruiting beacon shines ``recruit_range`` into the half disc in front of its side. A side at
the closed end of a pocket (a one-cell lane, or gear's last four-wide band between two rows of
docked modules) faces docked walls: Flocking robots seldom enter the pocket, and its beacon
reaches few of them. Such a side called for 350 s with nobody answering while 342 robots
flocked outside (gear, seed 0, 1,106 of 1,148 docked). After ``relay_after`` seconds of calling
with no candidate, the organism relays the call: the module at the pocket's mouth shines the
same beacon (the recruiter's, with its goal and docking pose) into open space, and the organism
passes the answers over its bus (``channels``).

``mouth`` finds that point from what a module knows, its organism map: a breadth-first search
from the new module's cell through free cells to the first *open* cell, the centre of a free
5 x 5 square (room to flock; a four-wide band is not open, a lane's mouth is). A side with open
space nearer than ``MIN_DEPTH`` steps is not in a pocket and is not relayed.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Container, Iterable

from shapec.lattice import DIRECTIONS, Cell

#: A call is relayed only from a pocket: open space this many steps away or more (from a
#: concave corner it is 4; none of the thesis' organisms has a deeper cell, even complete).
MIN_DEPTH = 5
#: The search gives up this many cells from the calling side (no mouth: no relay).
MAX_DEPTH = 40
#: An open cell has no module this many cells around it (a 5 x 5 square).
OPEN_RADIUS = 2
_AROUND = tuple(
    (dx, dy)
    for dx in range(-OPEN_RADIUS, OPEN_RADIUS + 1)
    for dy in range(-OPEN_RADIUS, OPEN_RADIUS + 1)
)


#: The cells a search looked at lie in this box: (x0, y0, x1, y1), bounds included.
Box = tuple[int, int, int, int]


def mouth(members: Container[Cell], start: Cell) -> Cell | None:
    """The first open cell (no cell of ``members`` within ``OPEN_RADIUS``) on a shortest path
    of free cells from ``start``, if it lies ``MIN_DEPTH`` to ``MAX_DEPTH`` steps away;
    ties go to the first of the four directions (+y, +x, -y, -x), so the answer is fixed by
    the map alone."""
    return mouth_in(members, start)[0]


def mouth_in(members: Container[Cell], start: Cell) -> tuple[Cell | None, Box]:
    """``mouth`` and the box of every cell the search asked ``members`` about: cells added
    to the map outside that box leave the answer as it is."""
    if start in members:
        return None, (start[0], start[1], start[0], start[1])
    seen = {start}
    frontier: deque[tuple[Cell, int]] = deque([(start, 0)])
    x0 = x1 = start[0]
    y0 = y1 = start[1]
    found: Cell | None = None
    while frontier:
        (x, y), depth = frontier.popleft()
        x0, x1, y0, y1 = min(x0, x), max(x1, x), min(y0, y), max(y1, y)
        if all((x + dx, y + dy) not in members for dx, dy in _AROUND):
            found = (x, y) if depth >= MIN_DEPTH else None
            break
        if depth == MAX_DEPTH:
            continue
        for dx, dy in DIRECTIONS:
            nxt = (x + dx, y + dy)
            if nxt not in seen and nxt not in members:
                seen.add(nxt)
                frontier.append((nxt, depth + 1))
    # Every cell asked about lies within OPEN_RADIUS of a cell taken from the frontier.
    r = OPEN_RADIUS
    return found, (x0 - r, y0 - r, x1 + r, y1 + r)


def outside(cells: Iterable[Cell], box: Box) -> bool:
    """Every one of ``cells`` lies outside ``box``."""
    x0, y0, x1, y1 = box
    return not any(x0 <= x <= x1 and y0 <= y <= y1 for x, y in cells)
