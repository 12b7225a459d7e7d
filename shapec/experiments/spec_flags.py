"""Sweep axes from command-line flags (``shapec sweep --organism/--algo/--robots/...``).

Flags build a spec on their own or replace the axes of a spec file; values are checked by the
same code as the file's keys (``spec_file``), and errors name the option.
"""

from __future__ import annotations

import itertools
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

from shapec import ranges
from shapec.errors import OptionError
from shapec.experiments.spec import Scalar, SweepSpec
from shapec.experiments.spec_file import check_axes, sized, spec_from_mapping


def parse_value(text: str) -> Scalar:
    """A flag value: true/false, an int, a float, else the text itself."""
    low = text.strip().lower()
    if low in ("true", "false"):
        return low == "true"
    for cast in (int, float):
        try:
            return cast(text)
        except ValueError:
            pass
    return text.strip()


def parse_int_list(option: str, text: str) -> list[int]:
    """``10,20,30`` or ``10:30:5`` (inclusive) or a mix; errors name the option."""
    out: list[int] = []
    for part in filter(None, (p.strip() for p in text.split(","))):
        try:
            if ":" in part:
                bits = [ranges.parse_whole(option, b) for b in part.split(":")]
                if len(bits) not in (2, 3) or (len(bits) == 3 and bits[2] <= 0):
                    raise ValueError(part)
                lo, hi, step = bits[0], bits[1], bits[2] if len(bits) == 3 else 1
                span = range(lo, hi + 1, step)
                # counted before it is written out, without len() (it overflows past 2**63)
                if len(out) + max(0, (hi - lo) // step + 1) > ranges.MAX_RUNS:
                    raise OptionError(option, f"lists more than {ranges.MAX_RUNS:,} values")
                out += span
            else:
                out.append(ranges.parse_whole(option, part))
        except ValueError:
            raise OptionError(option, f"{part!r} is not an integer, list or LO:HI[:STEP]") from None
    if not out:
        raise OptionError(option, "empty list")
    return out


def parse_algo_flag(text: str) -> dict[str, Any]:
    """``NAME`` or ``NAME:K=V,K=V`` (a value ``a|b|c`` varies over several) -> a spec entry."""
    name, _, rest = text.partition(":")
    entry: dict[str, Any] = {"name": name.strip(), "options": {}, "vary": {}}
    for part in filter(None, (p.strip() for p in rest.split(","))):
        k, eq, v = part.partition("=")
        if not eq or not k.strip():
            raise OptionError("--algo", f"{part!r}: options are K=V, e.g. astar:heuristic=euclid")
        k = k.strip().replace("-", "_")
        if "|" in v:
            entry["vary"][k] = [parse_value(x) for x in v.split("|")]
        else:
            entry["options"][k] = parse_value(v)
    return entry


@dataclass
class AxisFlags:
    """The sweep axes as given on the command line; None means "not given"."""

    name: str | None = None
    organisms: list[str] | None = None
    robots: str | None = None
    seeds: str | None = None
    algos: list[str] | None = None
    placement: dict[str, str] = field(default_factory=dict)  # key -> comma list
    run_timeout: float | None = None


def apply_flags(spec: SweepSpec | None, flags: AxisFlags, base: Path) -> SweepSpec:
    """The spec with every axis given as a flag replaced (or a spec from flags alone)."""
    data: dict[str, Any] = {}
    if flags.organisms:
        data["organisms"] = flags.organisms
    if flags.algos:
        data["algorithms"] = [parse_algo_flag(a) for a in flags.algos]
    if flags.robots is not None:
        data["robots"] = parse_int_list("--robots", flags.robots)
    if flags.seeds is not None:
        data["seeds"] = _seed_flag(flags.seeds)
    if flags.placement:
        data["placements"] = _placement_product(flags.placement)
    if spec is None:
        for need, flag in (("organisms", "--organism"), ("algorithms", "--algo")):
            if need not in data:
                raise OptionError(flag, "required when no SPEC file or --preset is given")
        data["name"] = flags.name or "sweep"
        if flags.run_timeout is not None:
            data["run_timeout"] = flags.run_timeout
        return spec_from_mapping(data, source="command line", base=base)
    return _merge(spec, data, flags, base)


def _merge(spec: SweepSpec, data: dict[str, Any], flags: AxisFlags, base: Path) -> SweepSpec:
    changes = check_axes(data, source="command line", base=base)
    if flags.run_timeout is not None:
        changes["run_timeout"] = flags.run_timeout
    if flags.name:
        changes["name"] = flags.name
    return sized(replace(spec, **changes), "command line")


def _seed_flag(text: str) -> ranges.Seeds:
    """``--seeds 40`` is 0..39; ``100:139`` is a range; ``--seeds 1,5,9`` lists them."""
    text = text.strip()
    if text.isascii() and text.isdigit():
        return ranges.seed_range("--seeds", 0, ranges.parse_whole("--seeds", text))
    m = re.fullmatch(r"([0-9]+)\s*:\s*([0-9]+)", text)
    if m:
        lo, hi = ranges.parse_whole("--seeds", m[1]), ranges.parse_whole("--seeds", m[2])
        return ranges.seed_range("--seeds", lo, hi - lo + 1)
    return ranges.seed_list("--seeds", parse_int_list("--seeds", text))


def _placement_product(axes: Mapping[str, str]) -> list[dict[str, Scalar]]:
    keys = list(axes)
    values: list[Sequence[Scalar]] = []
    for k in keys:
        # X,Y cells contain a comma, so a list of cells is separated by ';'; a value that
        # holds ';' itself (a group's seed places, X,Y;X,Y) lists its alternatives with '|'
        sep = "|" if "|" in axes[k] else ";" if (";" in axes[k] or k == "at") else ","
        values.append([parse_value(v) for v in axes[k].split(sep) if v.strip()])
    return [dict(zip(keys, combo, strict=True)) for combo in itertools.product(*values)]
