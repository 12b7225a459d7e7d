"""A sweep spec from a TOML file (or an equivalent mapping), every key checked.

Syntax errors name ``FILE:LINE:COL``; content errors name the file and the key. Layout (every
key but ``organisms`` and ``algorithms`` optional)::

    name = "my-sweep"
    description = "..."
    organisms = ["cross", "shapes/lizard.org", { name = "tshape", modules = [3, 4, 5] }]
    robots = [10, 20, 0]          # 0: rule Five (DAM); "default": the former's default
    seeds = 40                    # or [1, 2, 3] or { start = 100, count = 40 }
    run_timeout = 120             # wall seconds per run (crashed/timeout rows, never a hang)

    [[algorithms]]
    name = "astar"                # a registered algorithm, or any name with runner = "mod:fn"
    options = { planner = "joint", timeout = 300 }
    vary = { heuristic = ["euclid", "manhattan"] }

    [[placements]]
    start = "vertical"
"""

from __future__ import annotations

import itertools
import re
import tomllib
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from shapec import ranges
from shapec.errors import OptionError, ShapecError, SourceError, Span
from shapec.experiments.algorithms import ALGORITHMS, lookup
from shapec.experiments.spec import (
    GROUP_JOIN,
    AlgoSpec,
    OrganismRef,
    Params,
    Scalar,
    SweepSpec,
    size,
)
from shapec.shipped import find_example
from shapec.textfile import read_text

_TOP_KEYS = frozenset(
    {"name", "description", "organisms", "robots", "seeds", "run_timeout", "algorithms",
     "placements", "report"}
)  # fmt: skip
_ALGO_KEYS = frozenset({"name", "options", "vary", "runner", "label"})


class SpecError(ShapecError):
    """A sweep specification that cannot be used; the message names the file and the key."""

    exit_code = 2


def load_spec(path: Path) -> SweepSpec:
    """Read a sweep TOML file; errors name ``FILE:LINE:COL`` (syntax) or the key (content)."""
    return parse_spec(read_text(path), path)


def parse_spec(text: str, path: Path) -> SweepSpec:
    """Parse TOML text that came from ``path`` (relative organism paths start at its folder)."""
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as err:
        raise _toml_error(err, path, text) from err
    return spec_from_mapping(data, source=str(path), base=path.parent, text=text)


def _toml_error(err: tomllib.TOMLDecodeError, path: Path, text: str) -> ShapecError:
    msg = str(err)
    m = re.search(r"\s*\(at line (\d+), column (\d+)\)$", msg)
    if m is not None:
        return SourceError(msg[: m.start()], Span(int(m[1]), int(m[2])), path=path, text=text)
    end = re.search(r"\s*\(at end of document\)$", msg)
    if end is not None:  # point just past the last character
        lines = text.splitlines() or [""]
        span = Span(len(lines), len(lines[-1]) + 1)
        return SourceError(msg[: end.start()], span, path=path, text=text)
    return SpecError(f"{path}: error: {msg}")


def spec_from_mapping(
    data: Mapping[str, Any], *, source: str, base: Path, text: str | None = None
) -> SweepSpec:
    """Build a SweepSpec from decoded TOML (or an equivalent dict), checking every key;
    ``text``: the TOML it was decoded from (an unknown organism's error then points at it)."""
    where = _Where(source, text)
    where.unknown(data, _TOP_KEYS, "")
    if "organisms" not in data:
        raise where.error("organisms", "missing: list the organisms to form")
    if "algorithms" not in data:
        raise where.error("algorithms", "missing: list at least one [[algorithms]] entry")
    name = data.get("name", Path(source).stem)
    if not isinstance(name, str) or not name:
        raise where.error("name", "must be a non-empty string")
    timeout = data.get("run_timeout")
    if timeout is not None:  # NaN and inf too: a run limit is finite
        if not _is_number(timeout):
            raise where.error("run_timeout", "must be a positive number of seconds")
        timeout = where.check(ranges.seconds, "run_timeout", timeout)
    report = data.get("report", {})
    if not isinstance(report, dict):
        raise where.error("report", "must be a table")
    description = data.get("description", "")
    if not isinstance(description, str):
        raise where.error("description", "must be a string")
    algorithms = _algorithms(data["algorithms"], where)
    placements = _placements(data.get("placements", [{}]), where)
    _check_placement_keys(algorithms, placements, where)
    return sized(SweepSpec(
        name=name,
        description=description,
        organisms=_organisms(data["organisms"], where, base),
        algorithms=algorithms,
        robots=_robots(data.get("robots", ["default"]), where),
        seeds=_seeds(data.get("seeds", 1), where),
        placements=placements,
        run_timeout=float(timeout) if timeout is not None else None,
        report=report,
    ), source)  # fmt: skip


def sized(spec: SweepSpec, source: str) -> SweepSpec:
    """The spec, if it makes at most ``ranges.MAX_RUNS`` runs (counted, not made)."""
    _Where(source).check(ranges.runs, "seeds", size(spec))
    return spec


def check_axes(data: Mapping[str, Any], *, source: str, base: Path) -> dict[str, Any]:
    """The axes present in ``data`` (organisms, algorithms, robots, seeds, placements), checked
    as in a spec file and converted to ``SweepSpec`` fields; absent axes are left out."""
    where = _Where(source)
    changes: dict[str, Any] = {}
    if "organisms" in data:
        changes["organisms"] = _organisms(data["organisms"], where, base)
    if "algorithms" in data:
        changes["algorithms"] = _algorithms(data["algorithms"], where)
    if "robots" in data:
        changes["robots"] = _robots(data["robots"], where)
    if "seeds" in data:
        changes["seeds"] = _seeds(data["seeds"], where)
    if "placements" in data:
        changes["placements"] = _placements(data["placements"], where)
    return changes


@dataclass
class _Where:
    source: str
    text: str | None = None  # the spec file's text, when there is one

    def error(self, key: str, message: str) -> SpecError:
        return SpecError(f"{self.source}: error: {key}: {message}")

    def at_text(self, key: str, needle: str, message: str) -> ShapecError:
        """``FILE:LINE:COL: error: KEY: MESSAGE`` at ``needle``'s first place inside a string
        of the ``organisms`` list (TOML decoding keeps no places); else ``error``."""
        span = _string_place(self.text, "organisms", needle) if self.text else None
        if span is None:
            return self.error(key, message)
        assert self.text is not None
        return SourceError(f"{key}: {message}", span, path=self.source, text=self.text)

    def check(self, validator: Callable[..., Any], key: str, *args: Any) -> Any:
        """``validator(key, *args)`` from ``shapec.ranges``, its error named like ours."""
        try:
            return validator(key, *args)
        except OptionError as err:
            raise self.error(key, err.detail) from None

    def unknown(self, table: Mapping[str, Any], allowed: Iterable[str], prefix: str) -> None:
        allowed = set(allowed)
        for key in table:
            if key not in allowed:
                raise self.error(prefix + key, f"unknown key (known: {', '.join(sorted(allowed))})")


def _string_place(text: str, key: str, needle: str) -> Span | None:
    """Where ``needle`` first stands as a quoted string, or a ``+`` member of one, after the
    ``key =`` line."""
    start = re.search(rf"^\s*{re.escape(key)}\s*=", text, re.MULTILINE)
    if start is None:
        return None
    # the whole string, or one member of a "+" group in it
    pattern = r"([\"'])((?:[^\"'\n]*\+)?)" + re.escape(needle) + r"(?=[+\"'])"
    found = re.compile(pattern).search(text, start.end())
    if found is None:
        return None
    offset = found.start() + len(found[1]) + len(found[2])
    line = text.count("\n", 0, offset) + 1
    column = offset - (text.rfind("\n", 0, offset) + 1) + 1
    return Span(line, column, line, column + len(needle))


def _is_number(value: object) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool)


def resolve_organism(label: str, base: Path) -> Path | None:
    """A spec's organism: a path (relative to ``base``), else a name in the current folder's
    ``examples/``, else a shipped example's name (``cross`` or ``cross.org``)."""
    looks_like_path = label.endswith(".org") or "/" in label or "\\" in label
    candidates = [base / label] if looks_like_path else []
    if not looks_like_path:
        candidates += [base / f"{label}.org", Path.cwd() / "examples" / f"{label}.org"]
    found = next((c.resolve() for c in candidates if c.is_file()), None)
    if found is None:
        shipped = find_example(label, (".org",))  # None for a label with a folder in it
        found = shipped.resolve() if shipped is not None else None
    return found


def _organisms(value: Any, where: _Where, base: Path) -> tuple[OrganismRef, ...]:
    if not isinstance(value, list) or not value:
        raise where.error("organisms", "must be a non-empty list")
    refs: list[OrganismRef] = []
    for i, item in enumerate(value):
        key = f"organisms[{i}]"
        cuts: list[int | None] = [None]
        if isinstance(item, dict):
            where.unknown(item, {"name", "modules"}, key + ".")
            label, modules = item.get("name"), item.get("modules")
            if modules is not None:
                cuts = list(modules) if isinstance(modules, list) else [modules]
                if not all(isinstance(c, int) and not isinstance(c, bool) and c >= 1 for c in cuts):
                    raise where.error(key + ".modules", "must be positive integers")
        else:
            label = item
        members = _members(label, key, where, base)
        if len(members) > 1 and cuts != [None]:
            raise where.error(key + ".modules", "cuts one organism, not a group")
        label = GROUP_JOIN.join(n for n, _ in members) if len(members) > 1 else label
        paths = tuple(p for _, p in members)
        refs += [OrganismRef(label=label, path=paths[0], modules=c, also=paths[1:])
                 for c in cuts]  # fmt: skip
    return tuple(refs)


def _members(label: Any, key: str, where: _Where, base: Path) -> list[tuple[str, str]]:
    """The organisms ``label`` names and their files: one, or a group (several organisms
    formed at once from one swarm) written as a list or joined by ``+``. A name that names
    no organism is an error at its place in the spec file (``FILE:LINE:COL``)."""
    if isinstance(label, list):
        names = label
        if len(names) < 2:
            raise where.error(key, "a group lists at least two organisms")
    elif isinstance(label, str) and label:
        # a file whose name holds a "+" is that file, not a group
        whole = GROUP_JOIN not in label or resolve_organism(label, base) is not None
        names = [label] if whole else label.split(GROUP_JOIN)
    else:
        raise where.error(key, "must be a name or a path (string), or a list of them (a group)")
    members: list[tuple[str, str]] = []
    for name in names:
        if not isinstance(name, str) or not name.strip():
            raise where.error(key, f"a group's organisms are names or paths, got {name!r}")
        path = resolve_organism(name.strip(), base)
        if path is None:
            group = f" of the group {GROUP_JOIN.join(map(str, names))!r}" if len(names) > 1 else ""
            raise where.at_text(
                key, name.strip(), f"organism {name.strip()!r}{group} not found (a .org path, "
                "or a name in examples/)",
            )  # fmt: skip
        members.append((name.strip(), str(path)))  # twice: two copies, two seeds
    return members


def _algorithms(value: Any, where: _Where) -> tuple[AlgoSpec, ...]:
    if isinstance(value, dict):
        value = [value]
    if not isinstance(value, list) or not value:
        raise where.error("algorithms", "must be a non-empty list of tables")
    out: list[AlgoSpec] = []
    for i, item in enumerate(value):
        key = f"algorithms[{i}]"
        if isinstance(item, str):
            item = {"name": item}
        if not isinstance(item, dict):
            raise where.error(key, "must be a table with a name")
        where.unknown(item, _ALGO_KEYS, key + ".")
        out += _algo_entries(item, key, where)
    return tuple(out)


def _algo_entries(item: Mapping[str, Any], key: str, where: _Where) -> list[AlgoSpec]:
    name = item.get("name")
    if not isinstance(name, str) or not name:
        raise where.error(key + ".name", "missing or not a string")
    runner = item.get("runner")
    algo = lookup(name)
    if runner is None:
        if algo is None:
            known = ", ".join(sorted(ALGORITHMS))
            raise where.error(key + ".name", f"unknown algorithm {name!r} (known: {known})")
        runner = algo.runner
    elif not isinstance(runner, str) or not re.fullmatch(r"[\w.]+:\w+", runner):
        raise where.error(key + ".runner", "must be 'module:function'")
    options = _scalars(item.get("options", {}), key + ".options", where)
    vary = item.get("vary", {})
    if not isinstance(vary, dict):
        raise where.error(key + ".vary", "must be a table of lists")
    for opt, values in vary.items():
        if not isinstance(values, list) or not values:
            raise where.error(f"{key}.vary.{opt}", "must be a non-empty list")
        for v in values:
            _scalars({opt: v}, f"{key}.vary", where)
    accepted = algo.options if (algo is not None and item.get("runner") is None) else None
    for opt in list(options) + list(vary):
        if accepted is not None and opt not in accepted:
            known = ", ".join(sorted(accepted))
            raise where.error(f"{key}.options.{opt}", f"unknown option of {name} (known: {known})")
    label = item.get("label", "")
    if not isinstance(label, str):
        raise where.error(key + ".label", "must be a string")
    entries = []
    for combo in itertools.product(*vary.values()):
        opts = {**options, **dict(zip(vary, combo, strict=True))}
        entries.append(
            AlgoSpec(name=name, runner=runner, options=tuple(sorted(opts.items())), label=label)
        )
    return entries


def _scalars(value: Any, key: str, where: _Where) -> dict[str, Scalar]:
    if not isinstance(value, dict):
        raise where.error(key, "must be a table of NAME = VALUE")
    for opt, v in value.items():
        if not isinstance(v, str | int | float | bool):
            raise where.error(f"{key}.{opt}", "must be a string, number or boolean")
    return dict(value)


def _robots(value: Any, where: _Where) -> tuple[int | None, ...]:
    items = value if isinstance(value, list) else [value]
    out: list[int | None] = []
    for v in items:
        if v == "default":
            out.append(None)
        elif isinstance(v, int) and not isinstance(v, bool) and v >= 0:
            out.append(v)
        else:
            raise where.error("robots", f"{v!r}: use counts >= 0 (0 = rule Five) or 'default'")
    if not out:
        raise where.error("robots", "must not be empty")
    return tuple(out)


def _seeds(value: Any, where: _Where) -> ranges.Seeds:
    """A count (0..N-1), a list, or ``{start, count}``; a range is never written out."""
    if isinstance(value, bool):
        raise where.error("seeds", "must be a count, a list or {start, count}")
    if isinstance(value, int):
        return where.check(ranges.seed_range, "seeds", 0, value)
    if isinstance(value, ranges.Seeds):
        return value
    if isinstance(value, list):
        return where.check(ranges.seed_list, "seeds", value)
    if isinstance(value, dict):
        where.unknown(value, {"start", "count"}, "seeds.")
        start, count = value.get("start", 0), value.get("count")
        if not isinstance(start, int) or not isinstance(count, int):
            raise where.error("seeds", "{start, count} must be integers")
        return where.check(ranges.seed_range, "seeds", start, count)
    raise where.error("seeds", "must be a count, a list or {start, count}")


def _placements(value: Any, where: _Where) -> tuple[Params, ...]:
    if isinstance(value, dict):
        value = [value]
    if not isinstance(value, list) or not value:
        raise where.error("placements", "must be a non-empty list of tables")
    out = []
    for i, item in enumerate(value):
        scal = _scalars(item, f"placements[{i}]", where)
        out.append(tuple(sorted(scal.items())))
    return tuple(dict.fromkeys(out))


def _check_placement_keys(
    algorithms: Sequence[AlgoSpec], placements: Sequence[Params], where: _Where
) -> None:
    """A placement key no registry algorithm of the sweep reads is a typo, not a no-op."""
    for a in algorithms:
        algo = lookup(a.name)
        if algo is None or algo.options is None or a.runner != algo.runner:
            continue  # a custom runner reads what it likes
        for i, placement in enumerate(placements):
            where.unknown(dict(placement), algo.options, f"placements[{i}].")
