"""Matplotlib pictures of organisms: squares, fronts, ids, the seed and the recruitment order."""

from __future__ import annotations

import io
from typing import TYPE_CHECKING, Any

from shapec.compiler.ir import DIRECTIONS, Organism

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

SEED_COLOUR = "#d62728"  # the thesis drew the seed red
MODULE_COLOUR = "#2ca02c"  # and docked modules green


def draw_organism(ax: Axes, org: Organism, *, order: bool = True) -> None:
    """Draw ``org`` on ``ax``: one unit square per module, a bar on its front, its id.

    With ``order`` a thin arrow runs from each parent to the child it recruits, labelled
    with the recruitment step (the module's id), so the build order is visible.
    """
    from matplotlib.patches import FancyArrowPatch, Rectangle

    for m in org.modules:
        x, y = m.cell
        colour = SEED_COLOUR if m.id == 0 else MODULE_COLOUR
        ax.add_patch(Rectangle((x - 0.45, y - 0.45), 0.9, 0.9, fc=colour, ec="black", alpha=0.85))
        dx, dy = DIRECTIONS[m.heading]
        # The front: a thick bar along the side the module faces.
        fx, fy = x + 0.38 * dx, y + 0.38 * dy
        px, py = 0.35 * dy, 0.35 * dx
        ax.plot([fx - px, fx + px], [fy - py, fy + py], color="black", lw=3, solid_capstyle="butt")
        label = "S" if m.id == 0 else str(m.id)
        ax.text(x, y, label, ha="center", va="center", fontsize=9, color="white", weight="bold")
        if order and m.parent is not None:
            p = org.modules[m.parent].cell
            ax.add_patch(
                FancyArrowPatch(
                    p,
                    (x, y),
                    arrowstyle="->",
                    mutation_scale=8,
                    color="0.25",
                    lw=0.8,
                    shrinkA=9,
                    shrinkB=9,
                )
            )
    xs = [m.cell[0] for m in org.modules]
    ys = [m.cell[1] for m in org.modules]
    ax.set_xlim(min(xs) - 1, max(xs) + 1)
    ax.set_ylim(min(ys) - 1, max(ys) + 1)
    ax.set_aspect("equal")
    ax.set_xlabel("x (cells)")
    ax.set_ylabel("y (cells)")
    title = f"{org.name}: {len(org)} modules (S = seed, numbers = recruitment order)"
    ax.set_title(title, fontsize=10)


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
