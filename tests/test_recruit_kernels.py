"""The compiled path-ahead checks (``shapec.formers.dam.recruit_kernels``) return what the
recruit's numpy expressions return, bit for bit."""

from __future__ import annotations

import numpy as np

from shapec.formers.dam.recruit_kernels import near_path, path_ahead
from shapec.formers.dam.recruit_sensing import _resample


def _numpy_ahead(pts: np.ndarray, x: float, y: float) -> np.ndarray:
    d0 = np.hypot(pts[:, 0] - x, pts[:, 1] - y)
    k = int(np.argmin(d0))
    return pts[k : k + 12][d0[k : k + 12] > 0.6]


def test_the_compiled_path_checks_are_the_numpy_ones() -> None:
    rng = np.random.default_rng(3)
    hits = 0
    for n in range(400):
        # Lattice paths (ties between equally near points) and free ones.
        path = np.cumsum(rng.integers(-3, 4, (int(rng.integers(2, 7)), 2)) * 0.5, axis=0)
        if n % 2:
            path = path + rng.normal(0, 0.3, path.shape)
        pts = _resample(path.astype(float), 0.25)
        k = int(rng.integers(len(pts)))
        x, y = pts[k] + (rng.normal(0, 0.4, 2) if n % 3 else 0.0)
        got, want = path_ahead(pts, float(x), float(y)), _numpy_ahead(pts, float(x), float(y))
        assert got.shape == want.shape and np.array_equal(got, want)
        sensed = pts[k] + rng.normal(0, 2.0, (int(rng.integers(0, 9)), 2))
        if len(want) and len(sensed):
            dx = want[:, None, 0] - sensed[None, :, 0]
            d = np.hypot(dx, want[:, None, 1] - sensed[None, :, 1])
            close = d.min(axis=0) < 1.1
            assert np.array_equal(near_path(want, sensed, 1.1), np.flatnonzero(close))
            hits += int(close.any())
    assert hits > 20  # robots near the path among them
