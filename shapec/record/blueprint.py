"""The default blueprint saved in every recording: arena, organism, series, events, documents.

Layout (checked with headless-viewer screenshots, ``tools/viewer_screenshots.py``): the whole
arena on the left (y up through the world's flip transform); in the middle a close-up of the
goal cluster, where the organism forms (several organisms: one close-up each, side by side up
to four, else a tab each), above the event log and the documents (final statistics,
configuration, compiled plan); on the right robots per state and, on a plot of
their own, the modules docked (A*: robots on a goal cell). Ids are labelled where they can be
read: on every robot in small swarms, else only on docked modules in the organism view.
"""

from __future__ import annotations

from dataclasses import dataclass

import rerun.blueprint as rrb

from shapec.record import paths, style

#: Room around the arena in the initial view, in robot sides.
MARGIN = 1.0
#: Room around the goal cluster in the organism view, in cells.
GOAL_MARGIN = 2.5
#: Trails of big swarms are only shown for the last seconds (all of them are a grey fog).
SHORT_TRAIL_S = 10.0

Bounds = tuple[float, float, float, float]


@dataclass(frozen=True)
class RunShape:
    """What the layout needs to know about a run: its timeline and sizes."""

    timeline: str
    bounds: Bounds  # (x0, y0, x1, y1) of the world
    goal: Bounds | None = None  # (x0, y0, x1, y1) of the goal cells' centres
    robots: int = 0
    modules: int = 0
    search: bool = False  # A*: search series logged (timeline ``expansions``; no view of them)
    docked_series: bool = False  # a ``modules_docked`` series was logged
    other_series: bool = True  # series besides robots per state and modules docked (DAM)
    #: Several organisms: each one's label and the bounds of its goal cells' centres (one
    #: close-up view each, and a docked curve each in the modules-docked plot).
    organisms: tuple[tuple[str, Bounds], ...] = ()


def _flipped(bounds: Bounds, margin: float) -> rrb.VisualBounds2D:
    x0, y0, x1, y1 = bounds
    # The view sees the world through the y-flip, so world y in [y0, y1] spans [-y1, -y0].
    return rrb.VisualBounds2D(
        x_range=[x0 - margin, x1 + margin], y_range=[-y1 - margin, -y0 + margin]
    )


def _trail_range(run: RunShape) -> rrb.VisibleTimeRanges:
    start = rrb.TimeRangeBoundary.infinite()
    if run.robots > style.LABEL_LIMIT:
        start = (
            rrb.TimeRangeBoundary.cursor_relative(seconds=-SHORT_TRAIL_S)
            if run.timeline == paths.SIM_TIME
            else rrb.TimeRangeBoundary.cursor_relative(seq=-5)
        )
    return rrb.VisibleTimeRanges(
        timeline=run.timeline, start=start, end=rrb.TimeRangeBoundary.cursor_relative(seq=0)
    )


def _arena_view(run: RunShape) -> rrb.Spatial2DView:
    contents = [f"+ /{paths.ARENA}/**"]
    if run.robots > style.LABEL_LIMIT:  # hundreds of ids at full-arena zoom are only ink
        contents.append(f"- /{paths.ROBOT_LABELS}")
    return rrb.Spatial2DView(
        origin=paths.ARENA,
        contents=contents,
        name="Arena",
        background=style.ARENA_BACKGROUND,
        visual_bounds=_flipped(run.bounds, MARGIN),
        overrides={f"/{paths.TRAILS}": _trail_range(run)},
    )


def _organism_view(run: RunShape) -> rrb.Spatial2DView:
    """The goal cluster close up: docked modules with their ids, robots arriving."""
    assert run.goal is not None
    return _close_up("Organism (goal close-up)", run.goal)


def _close_up(name: str, goal: Bounds) -> rrb.Spatial2DView:
    contents = [f"+ /{paths.ARENA}/**", f"- /{paths.TRAILS}", f"- /{paths.PLAN_PATHS}"]
    return rrb.Spatial2DView(
        origin=paths.ARENA,
        contents=contents,
        name=name,
        background=style.ARENA_BACKGROUND,
        visual_bounds=_flipped(goal, GOAL_MARGIN),
    )


#: Up to this many organisms the close-ups share the middle column's top (a grid of views);
#: more are one tab each (a view a few dozen pixels wide shows nothing).
CLOSE_UPS_SIDE_BY_SIDE = 4


def _organism_views(run: RunShape) -> rrb.Container | rrb.View:
    """One close-up an organism (several organisms), or the goal's close-up (one)."""
    if not run.organisms:
        return _organism_view(run)
    # Named by the organism alone: a longer title is cut to a few letters in a narrow view.
    views = [_close_up(label, goal) for label, goal in run.organisms]
    if len(views) > CLOSE_UPS_SIDE_BY_SIDE:
        return rrb.Tabs(*views)
    if len(views) == 2:  # side by side: a narrow view shows less of the organism beside it
        return rrb.Horizontal(*views)
    return rrb.Grid(*views, grid_columns=2)


def _plots(run: RunShape) -> rrb.Container | rrb.View:
    states = rrb.TimeSeriesView(
        origin=paths.ROBOTS_PER_STATE,
        name="Robots per state",
        plot_legend=rrb.PlotLegend(corner=rrb.Corner2D.RightTop),
        axis_y=rrb.ScalarAxis(range=(0.0, max(1.0, run.robots * 1.05))),
    )
    below: list[rrb.View] = []
    docked = f"/{paths.series('modules_docked')}"
    if run.docked_series:
        several = bool(run.organisms)  # then a curve an organism below the total, named
        below.append(
            rrb.TimeSeriesView(
                origin=paths.SERIES,
                contents=[f"+ {docked}"] + ([f"+ {docked}/**"] if several else []),
                name="Modules docked",
                plot_legend=(rrb.PlotLegend(corner=rrb.Corner2D.LeftTop) if several
                             else rrb.PlotLegend(visible=False)),
                axis_y=rrb.ScalarAxis(range=(0.0, max(1.0, run.modules + 0.5))),
            )
        )
    others = [f"+ /{paths.SERIES}/**", f"- /{paths.ROBOTS_PER_STATE}"]
    if run.docked_series:
        others += [f"- {docked}"] + ([f"- {docked}/**"] if run.organisms else [])
    # No view of the A* search series (``/search``): a time-series view plots against the
    # active timeline, and the search's own (``expansions``) is not the replay's (``step``),
    # so such a panel was always empty. The series stay in the recording for a view made by
    # hand on that timeline; the final counts are in the statistics document.
    if run.other_series or not below:
        below.append(
            rrb.TimeSeriesView(
                origin=paths.SERIES,
                contents=others,
                name="Other series",
                plot_legend=rrb.PlotLegend(corner=rrb.Corner2D.LeftTop),
            )
        )
    lower = below[0] if len(below) == 1 else rrb.Tabs(*below)
    return rrb.Vertical(states, lower, row_shares=[1, 1])


def run_blueprint(run: RunShape) -> rrb.Blueprint:
    """The blueprint of a run (see the module docstring for the layout)."""
    documents = rrb.Tabs(
        rrb.TextLogView(origin=paths.EVENTS, name="Events"),
        rrb.TextDocumentView(origin=paths.STATISTICS, name="Final statistics"),
        rrb.TextDocumentView(origin=paths.CONFIG, name="Configuration"),
        rrb.TextDocumentView(origin=paths.PLAN, name="Plan"),
    )
    middle: rrb.Container | rrb.View = documents
    if run.goal is not None:
        middle = rrb.Vertical(_organism_views(run), documents, row_shares=[3, 2])
    shares = [7, 7, 5] if run.organisms else [9, 5, 5]  # several close-ups need the room
    return rrb.Blueprint(
        rrb.Horizontal(_arena_view(run), middle, _plots(run), column_shares=shares),
        rrb.TimePanel(timeline=run.timeline, state="collapsed"),
        rrb.BlueprintPanel(state="collapsed"),
        rrb.SelectionPanel(state="collapsed"),
    )


def default_blueprint(
    timeline: str, bounds: Bounds, *, search: bool = False
) -> rrb.Blueprint:
    """The blueprint for a run on ``timeline`` whose world spans ``bounds`` (no goal view)."""
    return run_blueprint(RunShape(timeline, bounds, search=search))


def goal_bounds(cells: object) -> Bounds | None:
    """(x0, y0, x1, y1) of goal cell centres, or None for no goal."""
    import numpy as np

    pts = np.asarray(cells, dtype=np.float64).reshape(-1, 2)
    if not len(pts):
        return None
    (x0, y0), (x1, y1) = pts.min(axis=0), pts.max(axis=0)
    return float(x0), float(y0), float(x1), float(y1)
