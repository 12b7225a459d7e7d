"""``shapec form``: form an organism with one former; the options of both, dispatched by --algo.

The command only gathers options into ``FormOptions``; ``shapec.cli.form_astar`` and
``shapec.cli.form_dam`` run the formers, the validator and the recorder.
"""

from __future__ import annotations

import importlib
from dataclasses import dataclass, field
from enum import StrEnum
from pathlib import Path
from typing import Annotated

import typer

from shapec.errors import OptionError


class Algo(StrEnum):
    dam = "dam"
    astar = "astar"


@dataclass
class FormOptions:
    """Every option of ``shapec form``; a former reads the ones that concern it."""

    file: Path
    algo: str
    robots: int | None = None
    rng_seed: int = 0
    timeout: float | None = None
    start: str | None = None
    map_file: Path | None = None
    from_file: Path | None = None
    record: Path | None = None
    no_record: bool = False
    force: bool = False
    out_dir: Path | None = None
    json: bool = False
    quiet: bool = False
    # A*
    planner: str = "joint"
    heuristic: str = "assignment"
    starts_file: Path | None = None
    at: str | None = None
    rotate: int = 0
    show_steps: bool = False
    paths: bool = False
    execute: bool = False
    # DAM
    recruit: str = "sequential"
    approach: str = "ompl"
    seed_at: str = "center"
    params: list[str] = field(default_factory=list)
    faults: list[str] = field(default_factory=list)
    lock_avoidance: str = "id"


def form(
    file: Annotated[Path, typer.Argument(help="Organism source file (.org).")],
    algo: Annotated[
        Algo, typer.Option("--algo", help="Former: dam (distributed) or astar.")
    ] = Algo.dam,
    robots: Annotated[
        int | None,
        typer.Option(
            "--robots", help="Swarm size; 0 = rule Five (5 x modules). Default: per former."
        ),
    ] = None,
    seed: Annotated[int, typer.Option("--seed", help="Random seed; same seed, same run.")] = 0,
    timeout: Annotated[
        float | None,
        typer.Option("--timeout", help="DAM: simulated seconds (400). A*: planning seconds (300)."),
    ] = None,
    start: Annotated[
        str | None,
        typer.Option("--start", help="Starts. DAM: random|lines. A*: vertical|horizontal|random."),
    ] = None,
    map_file: Annotated[
        Path | None, typer.Option("--map", help="MovingAI .map with obstacles.")
    ] = None,
    from_file: Annotated[
        Path | None, typer.Option("--from", help="Reconfigure: start as this other organism.")
    ] = None,
    record: Annotated[
        Path | None, typer.Option("--record", help="Where to write the .rrd recording.")
    ] = None,
    no_record: Annotated[bool, typer.Option("--no-record", help="Write no recording.")] = False,
    force: Annotated[
        bool, typer.Option("--force", help="Overwrite an existing recording.")
    ] = False,
    out_dir: Annotated[
        Path | None, typer.Option("--out", help="Parent folder of the run's output folder (runs/).")
    ] = None,
    json_out: Annotated[
        bool, typer.Option("--json", help="Print one JSON summary object.")
    ] = False,
    quiet: Annotated[bool, typer.Option("--quiet", help="No progress bar.")] = False,
    planner: Annotated[str, typer.Option("--planner", help="A*: joint | scalable.")] = "joint",
    heuristic: Annotated[
        str, typer.Option("--heuristic", help="A* joint: heuristic (default assignment).")
    ] = "assignment",
    starts_file: Annotated[
        Path | None, typer.Option("--starts", help="A*: start cells from a MovingAI .scen.")
    ] = None,
    at: Annotated[str | None, typer.Option("--at", help="A*: goal seed cell X,Y.")] = None,
    rotate: Annotated[int, typer.Option("--rotate", help="A*: goal rotation 0|90|180|270.")] = 0,
    show_steps: Annotated[bool, typer.Option("--show-steps", help="A*: draw each step.")] = False,
    paths: Annotated[bool, typer.Option("--paths", help="A*: include paths in --json.")] = False,
    execute: Annotated[
        bool, typer.Option("--execute", help="A*: execute the plan in the physics world.")
    ] = False,
    recruit: Annotated[
        str, typer.Option("--recruit", help="DAM: sequential (thesis) | parallel.")
    ] = "sequential",
    approach: Annotated[
        str, typer.Option("--approach", help="DAM: ompl (planned paths) | pcontrol (thesis).")
    ] = "ompl",
    seed_at: Annotated[
        str,
        typer.Option(
            "--seed-at",
            help="DAM: seed place center|left|right|top|bottom|left-top|right-bottom|X,Y.",
        ),
    ] = "center",
    param: Annotated[
        list[str] | None,
        typer.Option("--param", help="DAM: override a configuration value, NAME=VALUE."),
    ] = None,
    fault: Annotated[
        list[str] | None, typer.Option("--fault", help="DAM: inject a fault, NAME=VALUE.")
    ] = None,
    lock_avoidance: Annotated[
        str, typer.Option("--lock-avoidance", help="DAM: id (ascending ID) | priority.")
    ] = "id",
) -> None:
    """Form an organism from a swarm and record the run.

    Example: shapec form examples/cross.org --algo dam --seed 1
    """
    if seed < 0:  # numpy seeds its generators from non-negative integers only
        raise OptionError("--seed", f"must be a non-negative integer, got {seed}")
    opts = FormOptions(
        file=file, algo=algo.value, robots=robots, rng_seed=seed, timeout=timeout, start=start,
        map_file=map_file, from_file=from_file, record=record, no_record=no_record, force=force,
        out_dir=out_dir, json=json_out, quiet=quiet, planner=planner, heuristic=heuristic,
        starts_file=starts_file, at=at, rotate=rotate, show_steps=show_steps, paths=paths,
        execute=execute, recruit=recruit, approach=approach, seed_at=seed_at,
        params=list(param or []), faults=list(fault or []), lock_avoidance=lock_avoidance,
    )  # fmt: skip
    runner = importlib.import_module(f"shapec.cli.form_{opts.algo}")
    code = runner.run(opts)
    if code:
        raise typer.Exit(code)


def register(app: typer.Typer) -> None:
    app.command("form")(form)
