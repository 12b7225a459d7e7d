"""Colours and line widths: the thesis' state colours and the annotation context naming states.

Robots carry a class id (the index of their state in the trace's ``state_names``); the
annotation context logged on the arena gives each id its name and colour, so the viewer shows
"Recruitment" in red on hover and in the legend, not a bare number.
"""

from __future__ import annotations

import re
from collections.abc import Sequence

import rerun as rr

Rgb = tuple[int, int, int]

BLUE: Rgb = (30, 100, 230)
BLACK: Rgb = (20, 20, 20)
RED: Rgb = (220, 30, 30)
GREEN: Rgb = (20, 150, 60)

#: Colours by normalised state name (lower case, letters only). The thesis fixed four:
#: Flocking blue, recruiting black, Recruitment red, in organism green; the rest are ours.
STATE_COLOURS: dict[str, Rgb] = {
    "flocking": BLUE,
    "locatebeacon": BLACK,
    "recruiting": BLACK,
    "recruiter": BLACK,
    "recruitment": RED,
    "recruited": RED,
    "inorganism": GREEN,
    "organism": GREEN,
    "docked": GREEN,
    "seed": GREEN,
    "alignment": (240, 150, 0),
    "docking": (150, 60, 200),
    "disassembly": (140, 90, 40),
    "recover": (230, 70, 170),
    "recovery": (230, 70, 170),
    # Grid plans (A*): a robot waiting, moving, or on a goal cell.
    "waiting": (130, 130, 130),
    "moving": BLUE,
    "ongoal": GREEN,
}

#: Colours for states none of the names above match, in order of first use.
FALLBACK: tuple[Rgb, ...] = (
    (0, 170, 170),
    (130, 130, 0),
    (110, 110, 110),
    (0, 90, 120),
    (200, 120, 120),
    (90, 40, 90),
)

#: The grid plan's robot states (class ids index this tuple).
GRID_STATES: tuple[str, ...] = ("Waiting", "Moving", "OnGoal")

ARENA_BACKGROUND: Rgb = (255, 255, 255)
WALL: Rgb = (60, 60, 60)
OBSTACLE: Rgb = (90, 90, 90)
FREE_CELL: Rgb = (246, 246, 246)
GOAL_CELL: Rgb = (170, 210, 170)
GOAL_OUTLINE: Rgb = (120, 120, 120)  # grey: robots in the organism are green
APPROACH_PATH: Rgb = (230, 120, 0)
PLAN_PATH: Rgb = (190, 190, 220)

ROBOT_LINE = 0.05  # line radius of a robot outline, in robot sides
TRAIL_DOT = 0.04
WALL_LINE = 0.08
PATH_LINE = 0.04
TARGET_LINE = 0.08


def normalise(name: str) -> str:
    """A state name reduced to lower-case letters: 'In organism' and 'InOrganism' agree."""
    return re.sub(r"[^a-z]", "", name.lower())


def state_colours(names: Sequence[str]) -> list[Rgb]:
    """One colour per state: the known ones by name, the others distinct from each other."""
    spare = iter(FALLBACK * (1 + len(names) // len(FALLBACK)))
    return [STATE_COLOURS.get(normalise(n)) or next(spare) for n in names]


def annotation_context(names: Sequence[str]) -> rr.AnnotationContext:
    """Class id i -> state ``names[i]`` with its colour."""
    infos = [
        rr.AnnotationInfo(id=i, label=name, color=colour)
        for i, (name, colour) in enumerate(zip(names, state_colours(names), strict=True))
    ]
    return rr.AnnotationContext(infos)
