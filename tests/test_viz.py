"""``shapec show`` and the organism picture."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
from matplotlib.collections import LineCollection, PolyCollection
from typer.testing import CliRunner

from shapec.cli.main import app
from shapec.compiler.load import compile_file
from shapec.viz import SEED_COLOUR, draw_organism

EXAMPLES = Path(__file__).resolve().parent.parent / "examples"
PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


def test_picture_has_a_square_and_a_front_per_module_and_marks_the_seed() -> None:
    org = compile_file(EXAMPLES / "cross.org")
    fig, ax = plt.subplots()
    try:
        draw_organism(ax, org)
        (squares,) = [c for c in ax.collections if isinstance(c, PolyCollection)]
        (fronts,) = [c for c in ax.collections if isinstance(c, LineCollection)]
        assert len(squares.get_paths()) == len(fronts.get_segments()) == len(org)
        assert tuple(squares.get_facecolors()[0][:3]) == matplotlib.colors.to_rgb(SEED_COLOUR)
        # The seed faces north: its front bar lies along y = 0.38, across x.
        (x0, y0), (x1, y1) = fronts.get_segments()[0]
        assert y0 == y1 == 0.38 and x0 < 0 < x1
        labels = sorted(t.get_text() for t in ax.texts)
        assert labels == sorted(["S", *map(str, range(1, len(org)))])
        assert len(ax.patches) == len(org) - 1  # one recruitment arrow per docked module
    finally:
        plt.close(fig)


def test_show_writes_a_png_and_never_overwrites(tmp_path: Path) -> None:
    out = tmp_path / "cross.png"
    res = CliRunner().invoke(app, ["show", str(EXAMPLES / "cross.org"), "-o", str(out)])
    assert res.exit_code == 0, res.output
    assert out.read_bytes().startswith(PNG_MAGIC)
    before = out.read_bytes()
    res = CliRunner().invoke(app, ["show", str(EXAMPLES / "snake.org"), "-o", str(out)])
    assert res.exit_code != 0 and out.read_bytes() == before
    res = CliRunner().invoke(
        app, ["show", str(EXAMPLES / "cross.org"), "-o", str(tmp_path / "x.jpg")]
    )
    assert res.exit_code != 0 and not (tmp_path / "x.jpg").exists()
