"""Whether a DAM swarm fits, decided before the run starts: its start poses in the arena, and
the whole run in memory.

Random starts are drawn one by one, ``start_clearance`` apart, 2 sizes from the organism and
inside a 1-size margin: such a sampler jams near 0.7 robots per ``start_clearance``² of free
area (measured here: 0.69-0.72 on 30 x 30 and 60 x 60 arenas), so the rule accepts at most
``RANDOM_FILL`` (0.5) of a ``start_clearance``² each. The thesis' lines hold as many robots as
lines fit between the walls, a pair at a time. Memory: the world, controllers and streams
take about ``ROBOT_BYTES`` a robot (10 KB measured at 2,000 and 10,000 robots, and the
streams' blocks of uniforms), every trace sample about ``SAMPLE_BYTES`` a robot (the
samples, 13 bytes: float32 poses and int8 states, and the recording's columns as they are
written, about 55 bytes measured on a 10,000-robot, 3,000-sample recording), and the
members' organism maps about ``MAP_BYTES`` a module (linear: the organism's facts are
shared, ``shapec.formers.dam.member_map``), checked against the memory the system has
available. A swarm that does not fit is refused with the reason and the largest swarm that
fits, or when not even the organism's own robots fit, the longest ``--timeout`` that does
(``OptionError``: exit 2, no traceback).
"""

from __future__ import annotations

import math
from dataclasses import replace
from pathlib import Path

import numpy as np
from scipy import ndimage

from shapec.compiler.ir import Organism
from shapec.errors import OptionError
from shapec.formers.dam.arena import arena_size, swarm_size
from shapec.formers.dam.config import DamConfig
from shapec.lattice import Cell
from shapec.maps import GridMap

#: Random starts: robots accepted per start_clearance² of free area (the sampler jams near 0.7).
RANDOM_FILL = 0.5
#: Memory a robot takes besides its trace: pymunk bodies and joints, controller rows, streams.
ROBOT_BYTES = 32_000
#: Memory a robot takes per trace sample at the run's peak (samples, trace, recording).
SAMPLE_BYTES = 70
#: Memory a module takes in the members' organism maps: its fact in the organism's shared
#: table and its member's map, whose runs grow with the organism's depth
#: (``benchmarks/dam_memory.py``: 0.86 KB a module at 787 docked of block30, 1.0 KB at 1,459
#: of block50), with room for the deeper organisms.
MAP_BYTES = 2_000


def check_fit(
    org: Organism,
    cfg: DamConfig,
    *,
    source: Organism | None = None,
    grid: GridMap | None = None,
    available: int | None = None,
    robots: int | None = None,
) -> None:
    """Refuse (``OptionError`` on ``--robots``) a swarm whose start poses do not fit in its
    arena or whose run does not fit in ``available`` bytes (default: the system's available
    memory), naming the reason and the largest swarm that fits. ``robots``: the swarm when
    another rule sizes it (several organisms)."""
    n = robots if robots is not None else swarm_size(cfg, org, source)
    cells = list(org.cells()) + (list(source.cells()) if source else [])
    need = max(len(org), len(source) if source else 0)
    memory = available if available is not None else available_memory()
    why = _misfit(cfg, n, len(org), cells, grid, memory)
    if not why:
        return
    largest = _largest(cfg, need, n, len(org), cells, grid, memory)
    if largest:
        hint = f"at most {largest} robots fit"
    else:
        hint = f"no swarm of at least the {need} robots the organism needs fits"
        longest = longest_timeout(cfg, n, len(org), memory) if memory is not None else 0.0
        if longest > 0 and not _misfit(cfg, n, len(org), cells, grid, None):
            hint += f"; a --timeout of at most {longest:g} s fits these {n}"
    raise OptionError("--robots", f"{n} robots do not fit: {why}; {hint}")


def _misfit(
    cfg: DamConfig,
    n: int,
    modules: int,
    cells: list[Cell],
    grid: GridMap | None,
    memory: int | None,
) -> str:
    """Why ``n`` robots do not fit ("" when they do)."""
    width, height = arena_size(cfg, n, cells)
    free = n - 1  # the seed stands on its cell; every other robot needs a start pose
    room = start_capacity(cfg, width, height, cells, grid)
    if free > room:
        how = "on the start lines" if cfg.start == "lines" else "at random start poses"
        return (
            f"the {width:g} x {height:g} arena holds about {room} free robots {how} "
            f"(start_clearance {cfg.start_clearance:g})"
        )
    if memory is not None:
        bytes_needed = run_bytes(cfg, n, modules)
        if bytes_needed > memory:
            return (
                f"a {cfg.timeout_for(modules):g} s run needs about "
                f"{bytes_needed / 1e9:.1f} GB of memory, {memory / 1e9:.1f} GB are available "
                "(a shorter --timeout needs less)"
            )
    return ""


def _largest(
    cfg: DamConfig,
    need: int,
    n: int,
    modules: int,
    cells: list[Cell],
    grid: GridMap | None,
    memory: int | None,
) -> int:
    """The largest swarm from ``need`` up to ``n`` robots that fits (0 if none does)."""

    def fits(k: int) -> bool:
        return not _misfit(cfg, k, modules, cells, grid, memory)

    if not fits(need):
        return 0
    lo, hi = need, n  # fits(lo), not fits(hi)
    while hi - lo > 1:
        mid = (lo + hi) // 2
        lo, hi = (mid, hi) if fits(mid) else (lo, mid)
    return lo


def start_capacity(
    cfg: DamConfig, width: float, height: float, cells: list[Cell], grid: GridMap | None
) -> int:
    """How many free robots the start rule surely places in a ``width`` x ``height`` arena."""
    spacing = max(cfg.start_clearance, 1.6)
    if cfg.start == "lines":
        per_line = max(1, int((height - 2.0) // spacing))
        pairs = int((width / 4.0 - 1.0) // spacing) + 1 if width >= 4.0 else 0
        return 2 * pairs * per_line
    area = max(0.0, width - 2.0) * max(0.0, height - 2.0)
    if grid is not None:
        area *= 1.0 - float(np.mean(grid.blocked))
    elif cfg.obstacle_density > 0:
        area *= 1.0 - cfg.obstacle_density
    area = max(0.0, area - _organism_area(cells))
    if cfg.start_clearance <= 0:
        return int(area)  # only the organism and the obstacles keep robots apart
    return int(RANDOM_FILL * area / cfg.start_clearance**2)


def _organism_area(cells: list[Cell]) -> float:
    """Area no robot may start on: within 2 sizes of a cell (the lattice points within 2 in
    both axes of one, a slight overestimate of the discs)."""
    pts = np.asarray(cells, dtype=int).reshape(-1, 2)
    lo = pts.min(axis=0) - 2
    img = np.zeros(tuple(pts.max(axis=0) - lo + 3), dtype=bool)
    img[tuple((pts - lo).T)] = True
    return float(ndimage.binary_dilation(img, np.ones((5, 5), dtype=bool)).sum())


def run_bytes(cfg: DamConfig, robots: int, modules: int) -> int:
    """Peak memory of a run of ``robots`` robots to its time limit, estimated: the robots,
    their trace samples (and the recording's columns) and the members' organism maps."""
    samples = math.ceil(cfg.timeout_for(modules) / cfg.sample_period) + 2
    return robots * (ROBOT_BYTES + SAMPLE_BYTES * samples) + modules * MAP_BYTES


def longest_timeout(cfg: DamConfig, robots: int, modules: int, memory: int) -> float:
    """The longest time limit (whole seconds) whose run of ``robots`` robots fits in
    ``memory`` bytes by ``run_bytes``; 0 if none does."""
    samples = (memory - robots * ROBOT_BYTES - modules * MAP_BYTES) // (robots * SAMPLE_BYTES)
    longest = math.floor((samples - 2) * cfg.sample_period)
    if longest <= 0:
        return 0.0
    while longest > 0 and run_bytes(replace(cfg, timeout=float(longest)), robots, modules) > memory:
        longest -= 1  # the ceiling of the samples: the bound above may be a second long
    return float(longest)


def available_memory() -> int | None:
    """The memory the system has available (``MemAvailable``), or None where unknown."""
    try:
        for line in Path("/proc/meminfo").read_text().splitlines():
            if line.startswith("MemAvailable:"):
                return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        return None
    return None
