"""Colours and line widths: the thesis' state colours and the annotation context naming states.

Robots carry a class id (the index of their state in the trace's ``state_names``); the
annotation context logged on the arena gives each id its name and colour, so the viewer shows
"Recruitment" in red on hover and in the legend, not a bare number. Every colour must read on
the white arena and on the viewer's dark plots: the thesis drew LocateBeacon black, which
vanishes on a dark plot, so it is teal here.
"""

from __future__ import annotations

import re
from collections.abc import Sequence

import rerun as rr

Rgb = tuple[int, int, int]

BLUE: Rgb = (45, 115, 240)
BLACK: Rgb = (20, 20, 20)
TEAL: Rgb = (23, 190, 207)
RED: Rgb = (225, 35, 35)
GREEN: Rgb = (25, 160, 65)
WHITE: Rgb = (255, 255, 255)

#: Colours by normalised state name (lower case, letters only). The thesis fixed four:
#: Flocking blue, recruiting black (teal here: black cannot be read on a dark plot),
#: Recruitment red, in organism green; the rest are ours.
STATE_COLOURS: dict[str, Rgb] = {
    "flocking": BLUE,
    "locatebeacon": TEAL,
    "recruiting": TEAL,
    "recruiter": TEAL,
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
    "failed": (150, 150, 150),
    # Grid plans (A*): a robot waiting, moving, or on a goal cell.
    "waiting": (240, 150, 0),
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

#: Robot ids are drawn on every robot up to this many robots; above it only in the organism
#: view, on docked modules (a few dozen labels is what a 2D view can show legibly).
LABEL_LIMIT = 40
#: Ids are white text in the viewer's dark label boxes, whatever the robot's state colour.
LABEL: Rgb = WHITE

ROBOT_LINE = 0.07  # line radius of a robot outline, in robot sides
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
