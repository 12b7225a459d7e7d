"""The screenshot script drives rerun's headless viewer (skipped where no Vulkan driver is)."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest
from PIL import Image

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tools"))
import viewer_screenshots  # noqa: E402


@pytest.mark.slow
@pytest.mark.skipif(not viewer_screenshots.vulkan_available(), reason="no Vulkan driver")
def test_a_screenshot_of_a_recording(tmp_path: Path) -> None:
    rrd = tmp_path / "snake.rrd"
    form = [sys.executable, "-c", "from shapec.cli.main import run; run()", "form", "snake",
            "--algo", "astar", "--record", str(rrd), "--out", str(tmp_path / "runs")]  # fmt: skip
    subprocess.run(form, check=True, capture_output=True, timeout=120)
    shots = [sys.executable, str(ROOT / "tools" / "viewer_screenshots.py"), "--rrd", str(rrd),
             "--timeline", "step", "--at", "2", "--out", str(tmp_path / "shots")]  # fmt: skip
    res = subprocess.run(shots, capture_output=True, text=True, timeout=300)
    assert res.returncode == 0, res.stderr
    with Image.open(tmp_path / "shots" / "snake-2.png") as im:
        assert im.size == (1600, 900)
        assert len(im.getcolors(256) or []) > 8  # a drawn layout, not a blank frame
