"""Whether this process has the simulator's compiled kernels: a small swarm uses them once it has.

Above 200 robots (``sensing.PAIRWISE_MAX``, ``world.KERNEL_MIN``) a run loads numba and the
compiled sensor frame and step (``shapec.sim.kernels``, ``shapec.sim.step_kernels``) while it
is set up. A small swarm's numpy paths give the same floats, bit for bit (tested), and loading
costs 0.5-1.0 s of CPU once a process, more than a short run saves: a small swarm uses the
kernels only in a process that has loaded them (``load``): one that ran a large swarm, a worker
that runs many runs (``many_runs``: sweeps), or a run long enough to repay the load (the DAM
harness' rule, ``shapec.formers.dam.compiled``). Which path a run takes never changes its
result, only its cost.
"""

from __future__ import annotations

_state = {"loaded": False, "many": False}


def load() -> None:
    """Load the sensor frame's and the world step's kernels now (numba's import and the disk
    cache: 0.5-1.0 s of CPU and about 100 MB, once a process); after it every world and
    sensor frame of this process uses them, whatever the swarm's size."""
    if _state["loaded"]:
        return
    from shapec.sim import sensing
    from shapec.sim.step_kernels import warm

    sensing.load_frame_kernels()
    warm()
    _state["loaded"] = True


def loaded() -> bool:
    """Whether ``load`` ran in this process."""
    return _state["loaded"]


def many_runs() -> None:
    """Say that this process runs many simulations (a sweep's worker): its first run that can
    use the kernels loads them (``load``), and every later run uses them."""
    _state["many"] = True


def runs_many() -> bool:
    """Whether ``many_runs`` was said in this process."""
    return _state["many"]
