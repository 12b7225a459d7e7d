"""Write examples/random-32-32-10.map and its scenario (seeded): a small MovingAI pair to try
``shapec plan`` on without downloading the benchmark set.

The map has 10% obstacles and a connected free space (``shapec.maps.random_map``); the
scenario lists 256 start/goal pairs on distinct free cells, in MovingAI's format, with the
4-connected shortest path length as the optimal length.

    python tools/make_example_map.py        # rewrites the two files, identical for seed 2026
"""

from __future__ import annotations

from collections import deque
from pathlib import Path

import numpy as np

from shapec.maps import GridMap, ScenEntry, map_text, random_map, scen_text

SEED = 2026
PAIRS = 256


def bfs_length(grid: GridMap, start: tuple[int, int], goal: tuple[int, int]) -> int:
    """Shortest 4-connected path length from start to goal (the free space is connected)."""
    seen = {start: 0}
    queue = deque([start])
    while queue:
        x, y = queue.popleft()
        if (x, y) == goal:
            return seen[(x, y)]
        for nx, ny in ((x + 1, y), (x - 1, y), (x, y + 1), (x, y - 1)):
            if grid.free((nx, ny)) and (nx, ny) not in seen:
                seen[(nx, ny)] = seen[(x, y)] + 1
                queue.append((nx, ny))
    raise ValueError(f"{goal} unreachable from {start}")


def main() -> None:
    rng = np.random.default_rng(SEED)
    grid = random_map(32, 32, 0.10, rng)
    free = [(int(x), int(y)) for y, x in zip(*np.nonzero(~grid.blocked), strict=True)]
    starts = rng.permutation(len(free))[:PAIRS]
    goals = rng.permutation(len(free))[:PAIRS]
    name = f"{grid.name}.map"
    entries = [
        ScenEntry(i // 10, name, grid.width, grid.height, free[s], free[g],
                  float(bfs_length(grid, free[s], free[g])))
        for i, (s, g) in enumerate(zip(starts, goals, strict=True))
    ]  # fmt: skip
    out = Path(__file__).resolve().parents[1] / "examples"
    (out / name).write_text(map_text(grid), encoding="utf-8")
    (out / f"{grid.name}-random-1.scen").write_text(scen_text(entries), encoding="utf-8")
    print(f"wrote {out / name} and {grid.name}-random-1.scen ({PAIRS} pairs)")


if __name__ == "__main__":
    main()
