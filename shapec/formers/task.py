"""Building a ``FormTask`` from files: the organism, the organism to start from, the map.

Shared by ``shapec form`` and the sweeps, so both read their inputs the same way.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

from shapec.formers.base import FormTask


def load_task(
    file: Path,
    *,
    from_file: Path | None = None,
    map_file: Path | None = None,
    robots: int | None = None,
    seed: int = 0,
    order: str = "written",
    also: Sequence[Path] = (),
    record: bool = True,
) -> FormTask:
    """Compile the sources and read the map (ShapecError with FILE:LINE:COL on bad input);
    ``order="formable"`` re-orders the goal's siblings (``compiler.order``); ``also``: further
    organisms formed at once (``FormTask.extra``); ``record``: whether the run is recorded."""
    from shapec.compiler.load import compile_file
    from shapec.maps import read_map

    organism = compile_file(file, order)
    source = compile_file(from_file) if from_file is not None else None
    grid = read_map(map_file) if map_file is not None else None
    return FormTask(
        organism, source, grid, robots, seed, file=file, source_file=from_file,
        map_file=map_file, extra=tuple(compile_file(f, order) for f in also), record=record,
    )  # fmt: skip
