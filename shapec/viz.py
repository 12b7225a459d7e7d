"""Matplotlib pictures of organisms: squares, fronts, ids, the seed and the recruitment order."""

from __future__ import annotations

import io
from typing import TYPE_CHECKING, Any

from shapec.compiler.ir import Organism
from shapec.lattice import DIRECTIONS

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

SEED_COLOUR = "#d62728"  # the thesis drew the seed red
MODULE_COLOUR = "#2ca02c"  # and docked modules green


#: Above this many modules the ids are left out: at that scale they would only be ink.
MAX_LABELS = 2_000


def draw_organism(ax: Axes, org: Organism, *, order: bool = True) -> None:
    """Draw ``org`` on ``ax``: one unit square per module, a bar on its front, its id.

    With ``order`` a thin arrow runs from each parent to the child it recruits, labelled
    with the recruitment step (the module's id), so the build order is visible. Squares and
    fronts are two collections (not a patch per module), so 100,000 modules draw in seconds.
    """
    import numpy as np
    from matplotlib.collections import LineCollection, PolyCollection
    from matplotlib.patches import FancyArrowPatch

    cells = np.array([m.cell for m in org.modules], dtype=float)
    heads = np.array([DIRECTIONS[m.heading] for m in org.modules], dtype=float)
    corner = np.array([[-0.45, -0.45], [0.45, -0.45], [0.45, 0.45], [-0.45, 0.45]])
    colours = [MODULE_COLOUR] * len(org)
    colours[0] = SEED_COLOUR
    squares = PolyCollection(cells[:, None, :] + corner, facecolors=colours, edgecolors="black")
    squares.set_alpha(0.85)
    ax.add_collection(squares)
    # The front: a thick bar along the side each module faces.
    mid = cells + 0.38 * heads
    across = 0.35 * heads[:, ::-1]
    ax.add_collection(
        LineCollection(np.stack([mid - across, mid + across], axis=1), colors="black", lw=3)
    )
    if len(org) <= MAX_LABELS:
        for m in org.modules:
            label = "S" if m.id == 0 else str(m.id)
            ax.text(*m.cell, label, ha="center", va="center", fontsize=9, color="white",
                    weight="bold")  # fmt: skip
    if order:
        for m in org.modules[1:]:
            ax.add_patch(
                FancyArrowPatch(
                    org.modules[m.parent].cell,
                    m.cell,
                    arrowstyle="->",
                    mutation_scale=8,
                    color="0.25",
                    lw=0.8,
                    shrinkA=9,
                    shrinkB=9,
                )
            )
    ax.set_xlim(cells[:, 0].min() - 1, cells[:, 0].max() + 1)
    ax.set_ylim(cells[:, 1].min() - 1, cells[:, 1].max() + 1)
    ax.set_aspect("equal")
    ax.set_xlabel("x (cells)")
    ax.set_ylabel("y (cells)")
    title = f"{org.name}: {len(org)} modules (S = seed, numbers = recruitment order)"
    ax.set_title(title, fontsize=10)
    add_legend(ax, order=order)


def add_legend(ax: Axes, *, order: bool) -> None:
    """Say below the picture what squares, bars and arrows mean."""
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    handles: list[Any] = [
        Patch(facecolor=SEED_COLOUR, edgecolor="black", label="seed (id 0)"),
        Patch(facecolor=MODULE_COLOUR, edgecolor="black", label="module (id = order)"),
        Line2D([], [], color="black", lw=3, label="front: faces its parent (the seed: north)"),
    ]
    if order:
        handles.append(
            Line2D([], [], color="0.25", lw=0.8, marker=">", markersize=5,
                   label="arrow: parent -> the module it recruits")
        )  # fmt: skip
    ax.legend(handles=handles, loc="upper center", bbox_to_anchor=(0.5, -0.12), ncol=2,
              fontsize=8, frameon=False)  # fmt: skip


def organism_png(org: Organism, *, dpi: int = 120) -> bytes:
    """The organism drawn as a PNG image (headless Agg backend)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    xs = [m.cell[0] for m in org.modules]
    ys = [m.cell[1] for m in org.modules]
    w, h = max(xs) - min(xs) + 3, max(ys) - min(ys) + 3
    scale = min(0.6, 14 / max(w, h))
    fig, ax = plt.subplots(figsize=(max(4.0, w * scale), max(4.0, h * scale)))
    try:
        draw_organism(ax, org, order=len(org) <= 400)
        return png_bytes(fig, dpi=dpi, bbox_inches="tight")
    finally:
        plt.close(fig)


def png_bytes(fig: Figure, **savefig: Any) -> bytes:
    """``fig`` as PNG bytes, for an atomic write (``shapec.runs.atomic_write_bytes``)."""
    buf = io.BytesIO()
    fig.savefig(buf, format="png", **savefig)
    return buf.getvalue()
