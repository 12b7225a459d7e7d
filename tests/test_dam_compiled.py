"""Small swarms and the compiled kernels: the rule that loads them, and the same run either way."""

from __future__ import annotations

import subprocess
import sys

from shapec.formers.dam import compiled


def test_the_rule_keeps_short_runs_on_numpy() -> None:
    """A run of the thesis' sizes to a 400 s limit (10 robots, rule Five, the 30-robot
    benchmark row, up to 200 robots) never repays the load twice over; a 100-robot run to a
    708 s limit (a 60-module snake's) does."""
    for n in (10, 30, 35, 60, 150, 200):
        assert not compiled.repays(n, 400.0 / 0.1)
    assert compiled.repays(100, 708.0 / 0.1)
    assert compiled.saving(30) < compiled.saving(100)


def test_a_small_run_is_the_same_with_the_kernels_loaded() -> None:
    """The same small run, first in numpy (numba not even imported), then in a process of
    many runs (``many_runs``: the setup loads the kernels, and the world, frame, Flocking and
    metrics use them): the same trace and statistics to the bit."""
    code = (
        "import sys\n"
        "import numpy as np\n"
        "from shapec.compiler.ir import build\n"
        "from shapec.dsl.tree import TreeNode\n"
        "from shapec.formers.dam.config import DamConfig\n"
        "from shapec.formers.dam.harness import Harness\n"
        "from shapec.sim import compiled\n"
        "org = build('three', TreeNode((('F', TreeNode()), ('R', TreeNode()))))\n"
        "def run():\n"
        "    r = Harness(org, DamConfig(robots=30, timeout=40.0), 3).run()\n"
        "    return (r.trace.poses.tobytes(), r.trace.states.tobytes(), repr(r.robot_stats),\n"
        "            repr(r.organism_stats), r.max_overlap, r.final_cells)\n"
        "a = run()\n"
        "print('numba' in sys.modules, compiled.loaded())\n"
        "compiled.many_runs()\n"
        "b = run()\n"
        "print('numba' in sys.modules, compiled.loaded(), a == b)\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True)  # fmt: skip
    assert out.stdout.split() == ["False", "False", "True", "True", "True"]
