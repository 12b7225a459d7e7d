"""Every entity path and timeline name the recorder writes, in one place.

The arena lives under ``ARENA``; its child ``WORLD`` carries the y-flip transform (rerun's 2D
views are y-down, shapec's world is y-up), so everything drawn in world coordinates sits below
``WORLD``. Tests and the blueprint refer to these names, never to string literals.
"""

from __future__ import annotations

#: Timeline of physics runs: seconds of simulated time (stored as integer nanoseconds).
SIM_TIME = "sim_time"
#: Timeline of grid plans: the plan's step index.
STEP = "step"
#: Timeline of the A* search series: the expansion count at which a value was sampled.
EXPANSIONS = "expansions"

ARENA = "arena"
WORLD = f"{ARENA}/world"
BOUNDS = f"{WORLD}/bounds"
OBSTACLES = f"{WORLD}/obstacles"
GOAL_CELLS = f"{WORLD}/goal/cells"
GOAL_OUTLINE = f"{WORLD}/goal/outline"
#: Grid plans, and physics runs of more than ``sim.BATCH_ABOVE`` robots: every robot in one
#: entity, one row a sample. Smaller physics runs: the parent of one entity a robot (``robot``).
ROBOTS = f"{WORLD}/robots"
#: The column of ``ROBOTS`` holding each robot's heading [rad] in a big swarm's run.
HEADING = "heading"
#: The ids of the robots that carry a label at each sample, as labelled points: one entity
#: apart from the robots, so a view can leave every label out.
ROBOT_LABELS = f"{WORLD}/robot_labels"
TRAILS = f"{WORLD}/trails"
APPROACH = f"{WORLD}/approach"
PLAN_PATHS = f"{WORLD}/plan_paths"
RECRUIT_TARGET = f"{WORLD}/recruit_target"
#: Several organisms: a labelled frame around each organism's goal cells (static), one strip
#: an organism in the run's order (the render reads the names and frames back from it).
ORGANISMS = f"{WORLD}/goal/organisms"
#: Their names, shown above the frames (a strip's own label sits in its middle, on the modules).
ORGANISM_NAMES = f"{WORLD}/goal/organism_names"
#: Self-repair: a goal cell that was filled and is empty again, marked while it stays open;
#: a cell filled again after that (outlined from then on); a robot that dropped out (ringed).
VACANCIES = f"{WORLD}/repair/vacancies"
REFILLED = f"{WORLD}/repair/refilled"
DROPPED = f"{WORLD}/repair/dropped"

EVENTS = "events"
SERIES = "series"
ROBOTS_PER_STATE = f"{SERIES}/robots_per_state"
SEARCH = "search"

CONFIG = "docs/config"
PLAN = "docs/plan"
STATISTICS = "docs/statistics"


def robot(i: int) -> str:
    """The entity of robot ``i`` in a physics run (its outline, moved by a transform)."""
    return f"{ROBOTS}/{i}"


def approach(i: int) -> str:
    """The entity holding robot ``i``'s current planned approach path."""
    return f"{APPROACH}/{i}"


def organism_docked(k: int) -> str:
    """The series of modules docked in organism ``k`` of a several-organism run (below the
    run's own ``modules_docked``, so one plot holds both)."""
    return series(f"modules_docked/organism_{k}")


def series(name: str) -> str:
    """The entity of a named scalar series of a physics run or grid plan."""
    return f"{SERIES}/{_clean(name)}"


def search(name: str) -> str:
    """The entity of a named A* search series; a leading ``search/`` is not repeated."""
    return f"{SEARCH}/{_clean(name.removeprefix('search/'))}"


def _clean(name: str) -> str:
    """A series name as entity path parts: '/' keeps its meaning, other odd characters go."""
    parts = [p for p in name.split("/") if p]
    return "/".join("".join(ch if ch.isalnum() or ch in "_-" else "_" for ch in p) for p in parts)
