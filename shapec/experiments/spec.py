"""Sweep specifications: the sweep, its run specs, their stable keys and the expansion.

A sweep is the product organisms x robot counts x algorithms (each with options, and ``vary``
lists expanded) x placements x seeds. Every run spec has a stable key: a hash of the parameters
that decide its result (organism as written, module cut, robots, seed, algorithm, options,
placement), never of paths, wall-time limits or whether it is recorded, so the same sweep on
another machine or a Dask cluster names its runs the same way. A sweep comes from a TOML file
(``spec_file``) or from command-line flags (``spec_flags``).
"""

from __future__ import annotations

import hashlib
import itertools
import json
from collections.abc import Iterator, Mapping
from dataclasses import dataclass, field
from typing import Any

from shapec import ranges
from shapec.runs import slug

Scalar = str | int | float | bool
Params = tuple[tuple[str, Scalar], ...]

#: What joins the members of a group in its label (``cross+tshape+hshape``), as
#: ``shapec form A B`` joins their names.
GROUP_JOIN = "+"


@dataclass(frozen=True)
class OrganismRef:
    """An organism as the spec names it, the file it resolves to and an optional module cut."""

    label: str
    path: str
    modules: int | None = None  # keep only the first N modules in recruitment order
    #: A group (several organisms formed at once from one swarm): the further organisms'
    #: files; ``label`` then names every member, joined by ``GROUP_JOIN``.
    also: tuple[str, ...] = ()

    @property
    def name(self) -> str:
        return self.label if self.modules is None else f"{self.label}[{self.modules}]"


@dataclass(frozen=True)
class AlgoSpec:
    """One algorithm entry after ``vary`` expansion: fixed options and a runner."""

    name: str
    runner: str
    options: Params = ()
    label: str = ""

    @property
    def display(self) -> str:
        if self.label:
            return self.label
        if not self.options:
            return self.name
        return f"{self.name}(" + ",".join(f"{k}={v}" for k, v in self.options) + ")"


@dataclass(frozen=True)
class RunSpec:
    """One run: a pure function of these fields (the seed drives every random choice)."""

    organism: str  # label as written in the spec
    organism_path: str
    modules: int | None
    robots: int | None
    seed: int
    algo: str
    algo_label: str
    runner: str
    options: Params = ()
    placement: Params = ()
    run_timeout: float | None = None
    #: A group's further organisms (their files); the label names every member, so the key
    #: (which hashes the label as written) needs no more.
    also_paths: tuple[str, ...] = ()

    @property
    def organism_name(self) -> str:
        return self.organism if self.modules is None else f"{self.organism}[{self.modules}]"

    def identity(self) -> dict[str, Any]:
        """The parameters that decide the result (what the key hashes)."""
        return {
            "organism": self.organism,
            "modules": self.modules,
            "robots": self.robots,
            "seed": self.seed,
            "algo": self.algo,
            "options": dict(self.options),
            "placement": dict(self.placement),
        }

    @property
    def key(self) -> str:
        digest = hashlib.sha256(canonical_json(self.identity()).encode()).hexdigest()[:12]
        # robots None: the former's default count; "rNone" in a file name tells nobody anything
        robots = "" if self.robots is None else f"-r{self.robots}"
        return f"{slug(self.organism_name)}-{slug(self.algo)}{robots}-s{self.seed}-{digest}"

    def params(self) -> dict[str, Scalar]:
        """Options and placement merged: what a run function reads."""
        return {**dict(self.options), **dict(self.placement)}


@dataclass(frozen=True)
class SweepSpec:
    """A whole sweep before expansion."""

    name: str
    organisms: tuple[OrganismRef, ...]
    algorithms: tuple[AlgoSpec, ...]
    robots: tuple[int | None, ...] = (None,)
    seeds: ranges.Seeds = field(default_factory=lambda: ranges.Seeds(0, 1))
    placements: tuple[Params, ...] = ((),)
    run_timeout: float | None = None
    description: str = ""
    report: Mapping[str, Any] = field(default_factory=dict)

    def to_json(self) -> dict[str, Any]:
        """A JSON-able description (written beside the results table)."""
        return {
            "name": self.name,
            "description": self.description,
            "organisms": [_organism_json(o) for o in self.organisms],
            "algorithms": [
                {"name": a.name, "runner": a.runner, "options": dict(a.options), "label": a.label}
                for a in self.algorithms
            ],
            "robots": list(self.robots),
            "seeds": self.seeds.to_json(),
            "placements": [dict(p) for p in self.placements],
            "run_timeout": self.run_timeout,
            "report": dict(self.report),
        }


def _organism_json(org: OrganismRef) -> dict[str, Any]:
    # A group's members only when it is one: a single organism's entry stays as it was, so a
    # sweep folder made before groups existed still holds the same experiment.
    out: dict[str, Any] = {"label": org.label, "path": org.path, "modules": org.modules}
    if org.also:
        out["group"] = [org.path, *org.also]
    return out


def canonical_json(value: Any) -> str:
    """JSON with sorted keys and no spaces: equal values, equal text."""
    return json.dumps(value, sort_keys=True, separators=(",", ":"))


def size(spec: SweepSpec) -> int:
    """How many runs the sweep describes (before duplicates are dropped), without making them."""
    return (
        len(spec.organisms) * len(spec.robots) * len(spec.algorithms) * len(spec.placements)
        * len(spec.seeds)
    )  # fmt: skip


def expand(spec: SweepSpec) -> list[RunSpec]:
    """Every run of the sweep in a fixed order (seeds innermost); duplicates dropped."""
    return list(iter_runs(spec))


def iter_runs(spec: SweepSpec) -> Iterator[RunSpec]:
    """``expand``, one run at a time."""
    seen: set[str] = set()
    axes = itertools.product(spec.organisms, spec.robots, spec.algorithms, spec.placements)
    for org, robots, algo, placement in axes:
        for seed in spec.seeds:
            run = RunSpec(
                organism=org.label, organism_path=org.path, modules=org.modules, robots=robots,
                seed=seed, algo=algo.name, algo_label=algo.display, runner=algo.runner,
                options=algo.options, placement=placement, run_timeout=spec.run_timeout,
                also_paths=org.also,
            )  # fmt: skip
            if run.key not in seen:
                seen.add(run.key)
                yield run
