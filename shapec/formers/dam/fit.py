"""Whether a DAM swarm fits, decided before the run starts: its start poses in the arena, and
the whole run in memory.

Random starts are drawn one by one, ``start_clearance`` apart, 2 sizes from the organism and
inside a 1-size margin: such a sampler jams near 0.7 robots per ``start_clearance``² of free
area (measured here: 0.69-0.72 on 30 x 30 and 60 x 60 arenas), so the rule accepts at most
``RANDOM_FILL`` (0.5) of a ``start_clearance``² each. The thesis' lines hold as many robots as
lines fit between the walls, a pair at a time. Memory: the process itself ``BASE_BYTES``;
the world, controllers and streams about ``ROBOT_BYTES`` a robot (10 KB measured at 2,000
and 10,000 robots, and the streams' blocks of uniforms); every trace sample ``TRACE_BYTES``
a robot (13 bytes: float32 poses and int8 states, and the allocator's slack); the members'
organism maps about ``MAP_BYTES`` a module (linear: the organism's facts are shared,
``shapec.formers.dam.member_map``); and a run that is recorded ``RECORD_BASE_BYTES`` more
(rerun) and ``RECORD_BYTES`` a robot a sample more (the recording's columns, made from the
whole trace when the run ends, while the trace is still held). The sum is checked against
the memory the system has available; the figures are ``benchmarks/dam_fit_memory.py``'s. A swarm
that does not fit is refused with the reason and the largest swarm that fits, or when not
even the organism's own robots fit, the longest ``--timeout`` that does, and ``--no-record``
when the run fits without its recording (``OptionError``: exit 2, no traceback).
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
#: Memory of the process itself: the interpreter, numpy, scipy, pymunk, OMPL, the compiler,
#: parallel recruitment's tables (``benchmarks/dam_fit_memory.py``: 92 MB peak for snake's
#: 30 robots for 1 s, unrecorded, 235 MB for gear's 1,448, of which 46 MB are the robots'
#: ``ROBOT_BYTES``; block30 with 900 robots: 219 MB).
BASE_BYTES = 200_000_000
#: Memory a robot takes besides its trace: pymunk bodies and joints, controller rows, streams.
ROBOT_BYTES = 32_000
#: Memory a robot takes per trace sample: its float32 pose and int8 state (13 bytes) and the
#: allocator's slack (``benchmarks/dam_fit_memory.py``: 13.9 and 13.8 bytes at 2,000 and
#: 10,000 robots, the growth of the unrecorded peak between two time limits).
TRACE_BYTES = 14
#: Memory a recorded run takes more, once: rerun's library and its recording stream
#: (``benchmarks/dam_fit_memory.py``: 114 MB more for snake's 30 robots recorded).
RECORD_BASE_BYTES = 120_000_000
#: Memory a robot takes per trace sample more when the run is recorded: the recording's
#: columns, built from the whole trace when the run ends, while the trace is still held
#: (``benchmarks/dam_fit_memory.py``: 57 and 61 bytes at 2,000 and 10,000 robots).
RECORD_BYTES = 64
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
    record: bool = True,
) -> None:
    """Refuse (``OptionError`` on ``--robots``) a swarm whose start poses do not fit in its
    arena or whose run does not fit in ``available`` bytes (default: the system's available
    memory), naming the reason and the largest swarm that fits. ``robots``: the swarm when
    another rule sizes it (several organisms); ``record``: whether the run is recorded (its
    recording's columns count only then)."""
    n = robots if robots is not None else swarm_size(cfg, org, source)
    cells = list(org.cells()) + (list(source.cells()) if source else [])
    need = max(len(org), len(source) if source else 0)
    memory = available if available is not None else available_memory()
    fit = _Fit(cfg, len(org), cells, grid, memory, record)
    why = fit.misfit(n)
    if not why:
        return
    largest = _largest(fit, need, n)
    if largest:
        hint = f"at most {largest} robots fit"
    else:
        hint = f"no swarm of at least the {need} robots the organism needs fits"
        longest = longest_timeout(cfg, n, len(org), memory, record=record) if memory else 0.0
        if longest > 0 and not fit.misfit(n, arena_only=True):
            hint += f"; a --timeout of at most {longest:g} s fits these {n}"
    if record and not fit.misfit(n, record=False):
        bare = run_bytes(cfg, n, len(org), record=False)
        hint += f"; with --no-record these {n} fit (about {bare / 1e9:.1f} GB, no recording)"
    raise OptionError("--robots", f"{n} robots do not fit: {why}; {hint}")


class _Fit:
    """One swarm's world and memory, asked whether ``n`` robots of it fit."""

    def __init__(
        self,
        cfg: DamConfig,
        modules: int,
        cells: list[Cell],
        grid: GridMap | None,
        memory: int | None,
        record: bool,
    ) -> None:
        self.cfg, self.modules, self.cells, self.grid = cfg, modules, cells, grid
        self.memory, self.record = memory, record

    def misfit(self, n: int, *, arena_only: bool = False, record: bool | None = None) -> str:
        """Why ``n`` robots do not fit ("" when they do); ``arena_only``: their start poses
        alone; ``record``: as if the run were (or were not) recorded."""
        cfg = self.cfg
        width, height = arena_size(cfg, n, self.cells)
        free = n - 1  # the seed stands on its cell; every other robot needs a start pose
        room = start_capacity(cfg, width, height, self.cells, self.grid)
        if free > room:
            how = "on the start lines" if cfg.start == "lines" else "at random start poses"
            return (
                f"the {width:g} x {height:g} arena holds about {room} free robots {how} "
                f"(start_clearance {cfg.start_clearance:g})"
            )
        if arena_only or self.memory is None:
            return ""
        recorded = self.record if record is None else record
        bytes_needed = run_bytes(cfg, n, self.modules, record=recorded)
        if bytes_needed <= self.memory:
            return ""
        return (
            f"a {cfg.timeout_for(self.modules):g} s run needs about {bytes_needed / 1e9:.1f} GB "
            f"of memory{' with its recording' if recorded else ''}, "
            f"{self.memory / 1e9:.1f} GB are available (a shorter --timeout needs less)"
        )


def _largest(fit: _Fit, need: int, n: int) -> int:
    """The largest swarm from ``need`` up to ``n`` robots that fits (0 if none does)."""
    if fit.misfit(need):
        return 0
    lo, hi = need, n  # fits(lo), not fits(hi)
    while hi - lo > 1:
        mid = (lo + hi) // 2
        lo, hi = (mid, hi) if not fit.misfit(mid) else (lo, mid)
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


def sample_period(cfg: DamConfig) -> float:
    """The trace's sampling period as the harness takes it: every ``sample_period`` rounded
    to whole control ticks, at least one."""
    return cfg.control_period * max(1, round(cfg.sample_period / cfg.control_period))


def fixed_bytes(record: bool = True) -> int:
    """Memory a run takes whatever its size: the process, and rerun's when recorded."""
    return BASE_BYTES + (RECORD_BASE_BYTES if record else 0)


def sample_bytes(record: bool = True) -> int:
    """Memory a robot takes per trace sample: the trace's, and the recording's if recorded."""
    return TRACE_BYTES + (RECORD_BYTES if record else 0)


def run_bytes(cfg: DamConfig, robots: int, modules: int, *, record: bool = True) -> int:
    """Peak memory of a run of ``robots`` robots to its time limit, estimated: the robots,
    their trace samples (and, ``record``, the recording's columns) and the members'
    organism maps."""
    samples = math.ceil(cfg.timeout_for(modules) / sample_period(cfg)) + 2
    per_robot = ROBOT_BYTES + sample_bytes(record) * samples
    return fixed_bytes(record) + robots * per_robot + modules * MAP_BYTES


def longest_timeout(
    cfg: DamConfig, robots: int, modules: int, memory: int, *, record: bool = True
) -> float:
    """The longest time limit (whole seconds) whose run of ``robots`` robots fits in
    ``memory`` bytes by ``run_bytes``; 0 if none does."""
    per_sample = robots * sample_bytes(record)
    rest = memory - fixed_bytes(record) - robots * ROBOT_BYTES - modules * MAP_BYTES
    longest = math.floor((rest // per_sample - 2) * sample_period(cfg))
    if longest <= 0:
        return 0.0
    while (
        longest > 0
        and run_bytes(replace(cfg, timeout=float(longest)), robots, modules, record=record) > memory
    ):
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
