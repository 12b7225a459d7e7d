"""``shapec report RESULTS``: markdown tables (ours beside the thesis') and PNG figures.

RESULTS is a sweep folder, a results.csv, or a folder holding several sweep folders; each
table gets a section laid out by its preset (``[report] kind`` in the spec, else its name;
unknown sweeps get a generic table). Statistics are over completed runs (see ``aggregate``), with
the completion rate beside them; a cell "mean (min–max)" says so in the section's first line, and
counts print as whole numbers. Figures are matplotlib PNGs (Agg, headless): the mean with a
labelled min-max band per series along a numeric axis, points with min-max bars along a
categorical one (shapes, seed places), and the thesis' own values as crosses (each in the colour
of the series it belongs to) where it gave them. ``report.html`` beside ``report.md`` holds the
same text with the figures inline.
"""

from __future__ import annotations

import base64
import json
import re
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from shapec.errors import ShapecError
from shapec.experiments import thesis
from shapec.experiments.aggregate import Group, Summary, aggregate, value
from shapec.experiments.cells import band, fmt, md_table
from shapec.experiments.group_report import group_tables
from shapec.experiments.table import iter_tables, read_rows
from shapec.runs import atomic_write_bytes, atomic_write_text, slug
from shapec.viz import png_bytes

Row = dict[str, Any]


@dataclass
class Section:
    title: str
    body: str


def write_report(results: Path, out_dir: Path | None = None) -> Path:
    """Write ``report.md`` (and ``figures/``) for every results table under ``results``."""
    if not results.exists():
        raise ShapecError(f"error: {results}: no such file or folder")
    tables = list(iter_tables(results))
    if not tables:
        raise ShapecError(f"error: {results}: no results.csv found")
    out = out_dir if out_dir is not None else (results if results.is_dir() else results.parent)
    figures = out / "figures"
    parts = ["# shapec sweep report", ""]
    for table in tables:
        sec = section_for(table, figures, out)
        parts += [f"## {sec.title}", "", sec.body, ""]
    path = out / "report.md"
    text = "\n".join(parts)
    atomic_write_text(path, text, force=True)
    atomic_write_text(out / "report.html", to_html(text, out), force=True)
    return path


def to_html(markdown: str, base: Path) -> str:
    """The report as one HTML page: the figures inline (PNG data), so it travels as one file."""
    from markdown_it import MarkdownIt

    def inline(match: re.Match[str]) -> str:
        png = base / match.group(2)
        if not png.is_file():
            return match.group(0)
        data = base64.b64encode(png.read_bytes()).decode("ascii")
        return f"![{match.group(1)}](data:image/png;base64,{data})"

    body = MarkdownIt("commonmark").enable("table").render(
        re.sub(r"!\[((?:[^\[\]]|\[[^\]]*\])*)\]\(([^)\s]+\.png)\)", inline, markdown)
    )
    style = ("body{font-family:sans-serif;max-width:60em;margin:2em auto;line-height:1.4}"
             "table{border-collapse:collapse;margin:1em 0}td,th{border:1px solid #bbb;"
             "padding:.2em .5em;text-align:right}td:first-child,th:first-child{text-align:left}"
             "img{max-width:100%}")  # fmt: skip
    return (f"<!DOCTYPE html>\n<html><head><meta charset=\"utf-8\"><title>shapec sweep report"
            f"</title><style>{style}</style></head><body>\n{body}</body></html>\n")  # fmt: skip


def section_for(table: Path, figures: Path, out: Path) -> Section:
    meta = _meta(table)
    rows = read_rows(table)
    name = str(meta.get("name") or table.parent.name)
    kind = str((meta.get("report") or {}).get("kind") or name)
    writer = KINDS.get(kind, generic)
    seeds = sorted({int(r["seed"]) for r in rows if isinstance(r.get("seed"), int)})
    description = str(meta.get("description") or "")
    if description:  # a preset's "40 seeds" is what it asks for, not what this sweep ran
        description = re.sub(r"\b\d+ seeds\b", _seeds(seeds), description)
    head = (f"{description}\n\n" if description else "") + (
        f"Table: `{table}`; {len(rows)} runs ({_status_counts(rows)}), {_seeds(seeds)}"
        f"{_seed_range(seeds)}. A cell \"m (a–b)\" is the mean m over the completed runs of "
        "its row and their smallest (a) and largest (b) value; counts are whole numbers.\n\n"
    )
    ctx = _Ctx(name=name, figures=figures, out=out)
    groups = group_tables(rows)
    return Section(title=name, body=head + writer(rows, ctx) + (f"\n\n{groups}" if groups else ""))


@dataclass
class _Ctx:
    name: str
    figures: Path
    out: Path

    def figure(self, stem: str) -> Path:
        """Where a figure goes (``atomic_write_bytes`` makes the folder)."""
        return self.figures / f"{slug(self.name)}-{stem}.png"

    def link(self, path: Path, alt: str) -> str:
        return f"![{alt}]({path.relative_to(self.out)})"


def _meta(table: Path) -> dict[str, Any]:
    spec = table.parent / "sweep.json"
    if not spec.is_file():
        return {}
    try:
        return json.loads(spec.read_text(encoding="utf-8"))
    except (UnicodeDecodeError, json.JSONDecodeError) as err:
        raise ShapecError(
            f"error: {spec}: not a sweep description written by shapec ({err})"
        ) from None


def _seeds(seeds: Sequence[int]) -> str:
    return f"{len(seeds)} seed{'s' if len(seeds) != 1 else ''}"


def _seed_range(seeds: Sequence[int]) -> str:
    if not seeds:
        return ""
    if seeds == list(range(seeds[0], seeds[-1] + 1)):
        return f" ({seeds[0]}–{seeds[-1]})" if len(seeds) > 1 else f" ({seeds[0]})"
    return f" ({', '.join(map(str, seeds[:8]))}{', ...' if len(seeds) > 8 else ''})"


def _status_counts(rows: Sequence[Row]) -> str:
    counts: dict[str, int] = {}
    for r in rows:
        counts[r.get("status") or "?"] = counts.get(r.get("status") or "?", 0) + 1
    return ", ".join(f"{n} {s}" for s, n in sorted(counts.items()))


# ---------------------------------------------------------------- formatting


def rate(g: Group) -> str:
    return f"{100 * g.completion_rate:.0f}% of {g.runs}"


# ---------------------------------------------------------------- figures


Points = dict[str, list[tuple[float, float]]]


def band_plot(
    path: Path,
    series: dict[str, list[tuple[float, Summary]]],
    *,
    xlabel: str,
    ylabel: str,
    title: str,
    xticks: Sequence[str] | None = None,
    log: bool = False,
    thesis_points: Points | None = None,
    thesis_span: tuple[float, float] | None = None,
    thesis_label: str = "thesis",
) -> Path:
    """One figure of ``series`` (headless Agg backend).

    Along a numeric axis: the mean as a line with a shaded min-max band; along a categorical
    one (``xticks``): the mean as a point with a min-max bar, side by side per series, no line
    (shapes are not a scale). ``thesis_points``: series label -> the thesis' (x, value) for that
    series, a cross in the series' colour beside its points; ``thesis_span``: a range the thesis
    gave, hatched.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.patches import Patch

    fig, ax = plt.subplots(figsize=(6.4, 4.0), dpi=110)
    drawn = [(label, sorted(((x, s) for x, s in pts if s.n > 0), key=lambda p: p[0]))
             for label, pts in series.items()]  # fmt: skip
    drawn = [(label, pts) for label, pts in drawn if pts]
    width = 0.6 / max(1, len(drawn))
    colour: dict[str, Any] = {}
    for n, (label, pts) in enumerate(drawn):
        means = [s.mean for _, s in pts]
        if xticks is not None:
            xs = [x + (n - (len(drawn) - 1) / 2) * width for x, _ in pts]
            low = [m - s.min for m, (_, s) in zip(means, pts, strict=True)]
            high = [s.max - m for m, (_, s) in zip(means, pts, strict=True)]
            bars = ax.errorbar(xs, means, yerr=[low, high], fmt="o", capsize=3, label=label)
            colour[label] = bars.lines[0].get_color()
        else:
            xs = [x for x, _ in pts]
            (line,) = ax.plot(xs, means, marker="o", label=label)
            colour[label] = line.get_color()
            ax.fill_between(xs, [s.min for _, s in pts], [s.max for _, s in pts],
                            color=line.get_color(), alpha=0.18, linewidth=0)  # fmt: skip
    handles, labels = ax.get_legend_handles_labels()
    if drawn:
        what = "bars" if xticks is not None else "band"
        handles.append(Patch(color="0.6", alpha=0.4 if what == "band" else 1.0))
        labels.append(f"{what}: min–max over completed runs")
    offset = {label: (n - (len(drawn) - 1) / 2) * width if xticks is not None else 0.0
              for n, (label, _) in enumerate(drawn)}  # fmt: skip
    crosses = [(x + offset.get(label, 0.0), y, colour.get(label, "black"))
               for label, pts in (thesis_points or {}).items() for x, y in pts]  # fmt: skip
    if crosses:  # each in its series' colour, so two thesis values at one x tell apart
        ax.scatter([x for x, _, _ in crosses], [y for _, y, _ in crosses], marker="X", s=80,
                   c=[c for _, _, c in crosses], edgecolors="black", linewidths=0.8, zorder=5)
        handles.append(ax.scatter([], [], marker="X", s=80, c="white", edgecolors="black",
                                  linewidths=0.8))  # fmt: skip
        labels.append(f"{thesis_label}, in its series' colour")
    if thesis_span is not None:
        handles.append(ax.axhspan(thesis_span[0], thesis_span[1], facecolor="none",
                                  edgecolor="0.55", hatch="//", linewidth=0.8))  # fmt: skip
        labels.append(thesis_label)
    if xticks is not None:
        ax.set_xticks(range(len(xticks)), list(xticks))
        ax.set_xlim(-0.6, len(xticks) - 0.4)
    if log:
        ax.set_yscale("log")
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.set_title(title, fontsize=10)
    ax.grid(alpha=0.3)
    if handles:
        ax.legend(handles, labels, fontsize="x-small", loc="best", framealpha=0.85)
    fig.tight_layout()
    data = png_bytes(fig)
    plt.close(fig)
    atomic_write_bytes(path, data, force=True)
    return path


def _series(
    groups: Sequence[Group], metric: str, *, series_at: int, x_at: int, x_of: Callable[[Any], Any]
) -> dict[str, list[tuple[float, Summary]]]:
    out: dict[str, list[tuple[float, Summary]]] = {}
    for g in groups:
        x = x_of(g.key[x_at])
        if x is None:
            continue
        out.setdefault(str(g.key[series_at]), []).append((x, g.metrics[metric]))
    for pts in out.values():
        pts.sort(key=lambda p: p[0])
    return out


# ---------------------------------------------------------------- the presets


def dam_robots(rows: Sequence[Row], ctx: _Ctx) -> str:
    metrics = ["mean_distance", "min_distance", "max_distance", "sim_time_s",
               "redundant_recruits", "robots_used"]  # fmt: skip
    groups = aggregate(rows, ["organism", "robots"], metrics)
    table = md_table(
        ["shape", "robots", "formed", "distance per robot [m]", "time [s]", "redundant recruits"],
        [[str(g.key[0]), "Five" if g.key[1] == 0 else str(g.key[1]), rate(g),
          band(g.metrics["mean_distance"], 2), band(g.metrics["sim_time_s"]),
          band(g.metrics["redundant_recruits"])] for g in groups],
    )  # fmt: skip
    per_shape = aggregate(rows, ["organism"], metrics)
    beside = md_table(
        ["shape", "best time [s] thesis (T3.2)", "ours", "max distance [m] thesis (T3.1)", "ours",
         "min distance [m] thesis (T3.1)", "ours"],
        [[str(g.key[0]), fmt(thesis.T32_BEST_TIME_S.get(str(g.key[0]))),
          fmt(g.metrics["sim_time_s"].min),
          fmt(thesis.T31_DISTANCE_M.get(str(g.key[0]), (None,))[0], 2),
          fmt(g.metrics["max_distance"].max, 2),
          fmt(thesis.T31_DISTANCE_M.get(str(g.key[0]), (None, None))[1], 3),
          fmt(g.metrics["min_distance"].min, 3)] for g in per_shape],
    )  # fmt: skip
    figs = []
    x_of = lambda r: None if r in (0, None) else float(r)  # noqa: E731 - rule Five has no x
    for metric, label, stem in (
        ("mean_distance", "mean distance per robot [m]", "distance"),
        ("sim_time_s", "formation time [s]", "time"),
        ("redundant_recruits", "redundant recruits", "redundant"),
    ):
        series = _series(groups, metric, series_at=0, x_at=1, x_of=x_of)
        title = f"DAM: {label} (Figs. 3.19/3.21/3.22)"
        span = thesis.F322_REDUNDANT_RANGE if metric == "redundant_recruits" else None
        path = band_plot(ctx.figure(stem), series, xlabel="robots", ylabel=label, title=title,
                         thesis_span=span, thesis_label="thesis' range (Fig. 3.22)")  # fmt: skip
        figs.append(ctx.link(path, label))
    lo, hi = thesis.F322_REDUNDANT_RANGE
    return (
        f"{table}\n\nAgainst the thesis (best time over all robot counts; distances of a single "
        f"robot):\n\n{beside}\n\nThe thesis' redundant recruits ranged over {lo} to {hi} "
        "(Fig. 3.22).\n\n" + "\n".join(figs)
    )


def dam_starts(rows: Sequence[Row], ctx: _Ctx) -> str:
    groups = {(g.key[0], g.key[1]): g for g in aggregate(
        rows, ["organism", "start"], ["sim_time_s", "mean_distance"])}  # fmt: skip
    shapes = _shapes(rows)
    body = md_table(
        ["shape", "two lines: thesis mean [s]", "ours", "formed", "random: thesis mean [s]",
         "ours", "formed"],
        [[s, fmt(thesis.T33_MEAN_TIME_S.get(s, (None, None))[0]), _mean(groups, (s, "lines")),
          _rate(groups, (s, "lines")), fmt(thesis.T33_MEAN_TIME_S.get(s, (None, None))[1]),
          _mean(groups, (s, "random")), _rate(groups, (s, "random"))] for s in shapes],
    )  # fmt: skip
    series = {
        start: [(i, groups[(s, start)].metrics["sim_time_s"]) for i, s in enumerate(shapes)
                if (s, start) in groups]
        for start in ("lines", "random")
    }  # fmt: skip
    marks = {start: [(i, thesis.T33_MEAN_TIME_S[s][k]) for i, s in enumerate(shapes)
                     if s in thesis.T33_MEAN_TIME_S]
             for k, start in enumerate(("lines", "random"))}  # fmt: skip
    title = "DAM, 10 robots: two lines vs random (Table 3.3)"
    path = band_plot(ctx.figure("time"), series, xlabel="shape", ylabel="formation time [s]",
                     title=title, xticks=shapes, thesis_points=marks,
                     thesis_label="thesis' mean (Table 3.3)")  # fmt: skip
    return f"Mean formation time (Table 3.3):\n\n{body}\n\n{ctx.link(path, 'formation time')}"


def dam_seed_position(rows: Sequence[Row], ctx: _Ctx) -> str:
    groups = {g.key[0]: g for g in aggregate(rows, ["seed_at"], ["mean_distance", "sim_time_s"])}
    places = [p for p in thesis.T34_CROSS if p in groups] + [
        p for p in groups if p not in thesis.T34_CROSS
    ]
    out_rows = []
    for label, idx, metric, pick in (
        ("distance average [m]", 0, "mean_distance", "mean"),
        ("time average [s]", 1, "sim_time_s", "mean"),
        ("time minimum [s]", 2, "sim_time_s", "min"),
    ):
        cells = [label]
        for p in places:
            th = thesis.T34_CROSS.get(str(p))
            ours = getattr(groups[p].metrics[metric], pick)
            cells.append(f"{fmt(th[idx] if th else None, 2)} / {fmt(ours, 2)}")
        out_rows.append(cells)
    out_rows.append(["formed"] + [rate(groups[p]) for p in places])
    body = md_table(["statistic (thesis / ours)", *map(str, places)], out_rows)
    series = {"ours": [(i, groups[p].metrics["sim_time_s"]) for i, p in enumerate(places)]}
    marks = {"ours": [(i, thesis.T34_CROSS[str(p)][1]) for i, p in enumerate(places)
                      if str(p) in thesis.T34_CROSS]}  # fmt: skip
    path = band_plot(ctx.figure("time"), series, xlabel="seed position", ylabel="time [s]",
                     title="DAM Cross, 10 robots, by seed position (Table 3.4)",
                     xticks=[str(p) for p in places], thesis_points=marks,
                     thesis_label="thesis' mean (Table 3.4)")  # fmt: skip
    return f"Cross by seed position (Table 3.4):\n\n{body}\n\n{ctx.link(path, 'time by seed')}"


def _task(row: Row) -> str:
    return "transposition" if value(row, "from_at") is not None else "reconfiguration"


def astar_heuristics(rows: Sequence[Row], ctx: _Ctx) -> str:
    for r in rows:
        r["task"] = _task(r)
    groups = {(g.key[0], g.key[1]): g for g in aggregate(
        rows, ["heuristic", "task"], ["wall_plan_time_s", "expansions", "cost"])}  # fmt: skip
    names = list(dict.fromkeys([*thesis.T35_HEURISTIC_S, *(k[0] for k in groups)]))

    def ours(h: str, task: str) -> str:
        g = groups.get((h, task))
        if g is None:
            return "–"
        if g.completed == 0:
            return "DNF"
        m = g.metrics
        return f"{fmt(m['wall_plan_time_s'].mean, 3)} ({fmt(m['expansions'].mean, 0)} exp.)"

    def th(h: str, i: int) -> str:
        t = thesis.T35_HEURISTIC_S.get(h)
        if t is None:
            return "–"
        return "DNF" if t[i] is None else fmt(t[i], 2)

    body = md_table(
        ["heuristic", "reconfiguration: thesis [s]", "ours [s]", "transposition: thesis [s]",
         "ours [s]"],
        [[h, th(h, 0), ours(h, "reconfiguration"), th(h, 1), ours(h, "transposition")]
         for h in names if any(k[0] == h for k in groups)],
    )  # fmt: skip
    return (
        "Planning time per heuristic (Table 3.5; DNF: no plan within the time limit; our "
        "times are this machine's; the thesis' heuristics in its cost units, weight 5 on h; "
        f"assignment is ours):\n\n{body}"
    )


def astar_robots(rows: Sequence[Row], ctx: _Ctx) -> str:
    for r in rows:
        r["time_us"] = None if r.get("wall_plan_time_s") is None else r["wall_plan_time_s"] * 1e6
    metrics = ["time_us", "cost", "expansions"]
    groups = aggregate(rows, ["organism", "start", "heuristic", "modules"], metrics)
    by = {(str(g.key[0]), str(g.key[1]), str(g.key[2]), g.key[3]): g for g in groups}
    heuristics = sorted({str(g.key[2]) for g in groups})
    full = md_table(
        ["shape", "start", "heuristic", "modules", "solved", "time [us]", "cost", "expansions"],
        [[*map(str, g.key), rate(g), fmt(g.metrics["time_us"].mean, 0),
          fmt(g.metrics["cost"].mean, 1), fmt(g.metrics["expansions"].mean, 0)] for g in groups],
    )  # fmt: skip

    def at10(s: str, start: str, h: str) -> str:
        g = by.get((s, start, h, 10))
        if g is None:
            return "–"
        return "DNF" if g.completed == 0 else fmt(g.metrics["time_us"].mean, 0)

    t36 = md_table(
        ["shape", "vertical: thesis [us]", *(f"ours, {h}" for h in heuristics),
         "horizontal: thesis [us]", *(f"ours, {h}" for h in heuristics)],
        [[s, fmt(thesis.T36_TIME_US[s][0], 0), *(at10(s, "vertical", h) for h in heuristics),
          fmt(thesis.T36_TIME_US[s][1], 0), *(at10(s, "horizontal", h) for h in heuristics)]
         for s in thesis.SHAPES],
    )  # fmt: skip
    figs = []
    labelled = [Group((f"{g.key[0]} {g.key[1]} {g.key[2]}", g.key[3]), g.runs, g.completed,
                      g.statuses, g.metrics) for g in groups]  # fmt: skip
    for metric, label, stem, log in (
        ("time_us", "planning time [us]", "time", True),
        ("cost", "cost (0.2 per move)", "cost", False),
        ("expansions", "expansions", "expansions", True),
    ):
        series = _series(labelled, metric, series_at=0, x_at=1, x_of=float)
        marks, source = _astar_marks(metric, series)
        path = band_plot(ctx.figure(stem), series, xlabel="modules (robots)", ylabel=label,
                         title=f"joint A*: {label} (Figs. 3.24/3.26/3.27)", log=log,
                         thesis_points=marks, thesis_label=source)  # fmt: skip
        figs.append(ctx.link(path, label))
    exp10 = (
        ", ".join(
            f"{h} {fmt(g.metrics['expansions'].mean, 0) if g.completed else 'DNF'} ({start})"
            for (s, start, h, m), g in sorted(by.items(), key=lambda kv: str(kv[0]))
            if s == "tshape" and m == 10
        )
        or "–"
    )
    return (
        "Ten robots against Table 3.6 (our times are this machine's; euclid is the thesis "
        f"variant, weight 5 on h; assignment is ours):\n\n{t36}\n\n"
        f"Tshape with 10 robots: {thesis.F327_TSHAPE10_EXPANSIONS} expansions in the thesis "
        f"(Fig. 3.27); here: {exp10}.\n\nAll sizes:\n\n{full}\n\n" + "\n".join(figs)
    )


def _astar_marks(metric: str, series: dict[str, Any]) -> tuple[Points, str]:
    """The thesis' values on the A* figures: Table 3.6's ten-robot times on the euclid series
    (its variant), Fig. 3.27's Tshape expansion count on the first Tshape euclid series."""
    if metric == "time_us":
        marks = {f"{s} {start} euclid": [(10.0, thesis.T36_TIME_US[s][k])]
                 for s in thesis.SHAPES for k, start in enumerate(("vertical", "horizontal"))}
        return {k: v for k, v in marks.items() if k in series}, "thesis, 10 robots (Table 3.6)"
    if metric == "expansions":
        first = next((k for k in series if k.startswith("tshape ") and k.endswith(" euclid")), "")
        marks = {first: [(10.0, float(thesis.F327_TSHAPE10_EXPANSIONS))]} if first else {}
        return marks, "thesis, Tshape 10 robots (Fig. 3.27)"
    return {}, "thesis"


def compare(rows: Sequence[Row], ctx: _Ctx) -> str:
    metrics = ["sim_time_s", "mean_distance", "robots_used"]
    groups = aggregate(rows, ["organism", "algo_label", "start"], metrics)
    body = md_table(
        ["shape", "former", "start", "robots", "formed", "formation time [s]",
         "distance per robot [m]"],
        [[str(g.key[0]), str(g.key[1]), str(g.key[2]), fmt(g.metrics["robots_used"].mean, 0),
          rate(g), band(g.metrics["sim_time_s"]), band(g.metrics["mean_distance"], 2)]
         for g in groups],
    )  # fmt: skip
    shapes = _shapes(rows)
    figs = []
    plots = (("sim_time_s", "formation time [s]", "time"),
             ("mean_distance", "distance per robot [m]", "distance"))  # fmt: skip
    for metric, label, stem in plots:
        series: dict[str, list[tuple[float, Summary]]] = {}
        for g in groups:
            key = f"{g.key[1]} {g.key[2]}"
            series.setdefault(key, []).append((shapes.index(str(g.key[0])), g.metrics[metric]))
        path = band_plot(ctx.figure(stem), series, xlabel="shape", ylabel=label,
                         title=f"DAM vs executed A*: {label}", xticks=shapes)  # fmt: skip
        figs.append(ctx.link(path, label))
    return (
        "Both formers in the same pymunk world and units (A* plans executed by the same robots "
        "at the same speeds; the thesis could compare only A*'s planning time with DAM's "
        f"formation time):\n\n{body}\n\n" + "\n".join(figs)
    )


def generic(rows: Sequence[Row], ctx: _Ctx) -> str:
    axes = [a for a in ("organism", "modules", "robots", "algo_label") if
            len({str(value(r, a)) for r in rows}) > 1] or ["algo_label"]  # fmt: skip
    placement_keys = sorted({k for r in rows for k in (r.get("placement") or {})})
    axes += [k for k in placement_keys if len({str(value(r, k)) for r in rows}) > 1]
    shown = ("sim_time_s", "mean_distance", "redundant_recruits", "cost", "expansions",
             "wall_plan_time_s", *_former_columns(rows))  # fmt: skip
    numeric = [k for k in dict.fromkeys(shown) if k != "valid"
               and any(isinstance(r.get(k), int | float) for r in rows)]  # fmt: skip
    groups = aggregate(rows, axes, numeric)
    body = md_table(
        [*axes, "completed", *numeric],
        [[*map(str, g.key), rate(g), *(band(g.metrics[m], 2) for m in numeric)] for g in groups],
    )
    return body


def _former_columns(rows: Sequence[Row]) -> list[str]:
    """The own columns (``FormerPlugin.columns``) of every registered former in ``rows``."""
    from shapec.formers import registry

    known = set(registry.names())
    algos = dict.fromkeys(str(r.get("algo")) for r in rows)
    return [c for a in algos if a in known for c in registry.entry(a).columns]


def _shapes(rows: Sequence[Row]) -> list[str]:
    present = {str(r["organism"]) for r in rows}
    return [s for s in thesis.SHAPES if s in present] + sorted(present - set(thesis.SHAPES))


def _mean(groups: dict[Any, Group], key: Any) -> str:
    g = groups.get(key)
    return "–" if g is None else fmt(g.metrics["sim_time_s"].mean)


def _rate(groups: dict[Any, Group], key: Any) -> str:
    g = groups.get(key)
    return "–" if g is None else rate(g)


KINDS: dict[str, Callable[[Sequence[Row], _Ctx], str]] = {
    "dam-robots": dam_robots,
    "dam-starts": dam_starts,
    "dam-seed-position": dam_seed_position,
    "astar-heuristics": astar_heuristics,
    "astar-robots": astar_robots,
    "compare": compare,
}
