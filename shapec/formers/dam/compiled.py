"""When a small DAM swarm loads the compiled kernels (numba), and loading them all at once.

Above 200 robots a run always uses the compiled sensor frame, step, Flocking and metrics
(``shapec.sim.compiled``, ``shapec.formers.dam.kernels``). Below, the numpy paths give the same
floats, bit for bit, and the kernels cost ``LOAD_S`` of CPU to load once a process: a small run
loads them in its setup only where that is repaid (``wanted``): in a process that runs many
runs (a sweep's worker, ``shapec.sim.compiled.many_runs``), or when even a run that forms at
half its time limit repays the load (``repays``). Short runs (the thesis' shapes: 400 s limits,
formed in 40-200 s) keep the numpy paths.
"""

from __future__ import annotations

from shapec.formers.dam import kernels
from shapec.sim import compiled

#: CPU seconds numba and every kernel take to load once a process: 0.55-0.75 s measured at a
#: load of 8-12 on the 2-core machine here, 0.8-1.0 s at 13 (the rule takes the larger).
LOAD_S = 0.9
#: The rule's margin: the kernels must repay the load this many times over the time limit (a
#: run that forms at half its limit still breaks even).
MARGIN = 2.0


def saving(n: int) -> float:
    """CPU seconds the kernels save a control tick of ``n`` robots (at the default 0.05 s
    step, two a tick; a finer step saves more): a line under what ``nice python
    benchmarks/dam_speed.py --robots 30 60 100 150 200 --timeout 100`` measured without and
    with ``--compiled`` at a load of 10-12 (230, 260, 320, 880 and 960 us a tick; 0.65-0.73 s
    to load)."""
    return (180.0 + 1.3 * n) * 1e-6


def repays(n: int, ticks: float) -> bool:
    """Whether a run of ``n`` robots whose time limit is ``ticks`` control ticks repays the
    load ``MARGIN`` times over if it runs to its limit (the limit is all a run knows of its
    length: most runs form well before it)."""
    return ticks * saving(n) >= MARGIN * LOAD_S


def wanted(n: int, ticks: float) -> bool:
    """Whether a run of ``n`` robots (``ticks``: its time limit in control ticks) loads the
    kernels in its setup: not if the process has them already (then it uses them); yes in a
    process of many runs, or if the run ``repays`` them. Above ``sensing.PAIRWISE_MAX``
    robots the world and the sensors load them anyway."""
    if compiled.loaded() or n <= 0:
        return False
    return compiled.runs_many() or repays(n, ticks)


def load() -> None:
    """Load every compiled kernel a DAM run uses (the sensor frame, the world's step,
    Flocking and Recover, the metrics' counts): once a process; every later run of the
    process uses them, whatever its size."""
    compiled.load()
    kernels.load()


def kernels_loaded() -> bool:
    """Whether this process has the kernels (``load`` ran in it): then a small run's lattice
    queries run compiled too (``shapec.sim.lattice_kernels``, loaded with the run's planners,
    about 0.5 s more once a process)."""
    return compiled.loaded()


def prepare(n: int, ticks: float) -> None:
    """The setup's part: load the kernels if this run wants them (``wanted``)."""
    if wanted(n, ticks):
        load()
