"""The default blueprint saved in every recording: arena, series, events and documents.

Layout: the 2D arena on the left (y up through the world's flip transform, the whole arena in
view, trails accumulating up to the time cursor), and on the right the scalar series, the event
log and tabs with the statistics, configuration and compiled plan.
"""

from __future__ import annotations

import rerun.blueprint as rrb

from shapec.record import paths, style

#: Room around the arena in the initial view, in robot sides.
MARGIN = 1.0


def _arena_view(timeline: str, bounds: tuple[float, float, float, float]) -> rrb.Spatial2DView:
    x0, y0, x1, y1 = bounds
    # The view sees the world through the y-flip, so world y in [y0, y1] spans [-y1, -y0].
    visual = rrb.VisualBounds2D(
        x_range=[x0 - MARGIN, x1 + MARGIN], y_range=[-y1 - MARGIN, -y0 + MARGIN]
    )
    up_to_cursor = rrb.VisibleTimeRanges(
        timeline=timeline,
        start=rrb.TimeRangeBoundary.infinite(),
        end=rrb.TimeRangeBoundary.cursor_relative(seq=0),
    )
    return rrb.Spatial2DView(
        origin=paths.ARENA,
        name="Arena",
        background=style.ARENA_BACKGROUND,
        visual_bounds=visual,
        overrides={f"/{paths.TRAILS}": up_to_cursor},
    )


def default_blueprint(
    timeline: str, bounds: tuple[float, float, float, float], *, search: bool = False
) -> rrb.Blueprint:
    """The blueprint for a run on ``timeline`` whose world spans ``bounds`` = (x0, y0, x1, y1).

    ``search`` adds a plot of the A* search series (on the ``expansions`` timeline).
    """
    plots: list[rrb.View] = [rrb.TimeSeriesView(origin=paths.SERIES, name="Series")]
    if search:
        plots.append(
            rrb.TimeSeriesView(origin=paths.SEARCH, name=f"Search (timeline {paths.EXPANSIONS})")
        )
    documents = rrb.Tabs(
        rrb.TextDocumentView(origin=paths.STATISTICS, name="Statistics"),
        rrb.TextDocumentView(origin=paths.CONFIG, name="Configuration"),
        rrb.TextDocumentView(origin=paths.PLAN, name="Plan"),
    )
    side = rrb.Vertical(
        rrb.Tabs(*plots) if search else plots[0],
        rrb.TextLogView(origin=paths.EVENTS, name="Events"),
        documents,
        row_shares=[2, 2, 1],
    )
    return rrb.Blueprint(
        rrb.Horizontal(_arena_view(timeline, bounds), side, column_shares=[3, 2]),
        rrb.TimePanel(timeline=timeline, expanded=True),
        rrb.BlueprintPanel(state="collapsed"),
        rrb.SelectionPanel(state="collapsed"),
    )
