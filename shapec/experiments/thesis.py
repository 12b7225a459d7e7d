"""The thesis' own numbers (section 3.3 of the source thesis), printed beside ours by the report.

Shapes are keyed by the example names (tshape, hshape, ishape, snake, cross).
"""

from __future__ import annotations

SHAPES: tuple[str, ...] = ("tshape", "hshape", "ishape", "snake", "cross")

#: Table 3.1: largest and smallest distance of one robot [m] (and where the seed was).
T31_DISTANCE_M: dict[str, tuple[float, float, str]] = {
    "hshape": (104.11, 0.175, "top"),
    "cross": (120.14, 0.202, "right-bottom"),
    "tshape": (96.93, 0.204, "left"),
    "snake": (103.62, 0.206, "top"),
    "ishape": (113.76, 0.212, "bottom"),
}
#: Table 3.2: best formation time [s] over all DAM runs.
T32_BEST_TIME_S: dict[str, float] = {
    "tshape": 70, "snake": 82, "ishape": 92, "cross": 94, "hshape": 98,
}  # fmt: skip
#: Table 3.3: mean formation time [s], 10 robots: (non-random = two lines, random).
T33_MEAN_TIME_S: dict[str, tuple[float, float]] = {
    "tshape": (146, 156), "hshape": (176, 212), "ishape": (194, 234),
    "snake": (134, 182), "cross": (172, 200),
}  # fmt: skip
#: Table 3.4: Cross, 10 robots, by seed position: (mean distance [m], mean time, min time [s]).
T34_CROSS: dict[str, tuple[float, float, float]] = {
    "right": (23.68, 138, 101),
    "left": (24.57, 145, 97),
    "right-bottom": (28.8, 169, 110),
    "left-top": (31.18, 179, 101),
}
#: Table 3.5: planning time [s] per heuristic: (reconfiguration, transposition + formation);
#: None = did not finish within 5 minutes.
T35_HEURISTIC_S: dict[str, tuple[float | None, float | None]] = {
    "euclid": (0.27, 0.15),
    "euclid2": (0.10, 0.16),
    "manhattan": (0.09, 0.15),
    "manhattan-tiebreak": (0.09, 0.14),
    "euklid_sum": (1.26, None),
    "euklid_avg": (0.75, None),
    "euklid_max": (9.07, None),
    "euklid_w": (3.7, None),
    "dijkstra": (None, None),
}
#: Table 3.6: planning time [us], 10 robots: (vertical, horizontal start line).
T36_TIME_US: dict[str, tuple[float, float]] = {
    "tshape": (701, 26326), "hshape": (424, 204), "ishape": (166, 517),
    "snake": (2634, 3186), "cross": (325, 429),
}  # fmt: skip
#: Fig. 3.27: the one expansion count the text gives (Tshape, 10 robots).
F327_TSHAPE10_EXPANSIONS = 20533
#: Fig. 3.22: redundant recruits ranged over 10 to 50 depending on shape and robot count.
F322_REDUNDANT_RANGE = (10, 50)
