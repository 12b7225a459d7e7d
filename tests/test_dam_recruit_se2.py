"""The se2 recruit's bump and progress rules on hand-made paths (no world): a graze along a
docked module does not stop it, a lasting contact counts once, a path that ends just off the
docking line docks from there, and a recruit that does not move although told to replans."""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from shapec.formers.dam.config import DamConfig
from shapec.formers.dam.geometry import side_geometry
from shapec.formers.dam.messages import Beacon
from shapec.formers.dam.recruit import DOCK_PHASES, RecruitBrain

CFG = DamConfig(approach="se2")
NOBODY = np.zeros((0, 2))


def beacon() -> Beacon:
    # recruiter at (10, 10), its side R faces +x: goal (12, 10) facing -x, dock pose (11, 10)
    face, normal, goal, dock = side_geometry(10.0, 10.0, 0, 1, 1.0)
    return Beacon(0, 1, face, normal, goal, dock, (1, 0), 3, ((10.0, 10.0),))


class ToGoal:
    """A planner that drives straight from the start to the goal."""

    def __init__(self) -> None:
        self.calls = 0

    def plan(self, start, goal, **kw):
        self.calls += 1
        return np.array([start[:2], goal[:2]])


def recruit(cfg: DamConfig = CFG) -> tuple[RecruitBrain, ToGoal]:
    planner = ToGoal()
    return RecruitBrain(3, beacon(), cfg, 0.0, planner), planner


FAR = (16.0, 13.0, math.atan2(10.0 - 13.0, 12.0 - 16.0))  # 5 away, facing the goal


def test_a_side_graze_does_not_stop_an_se2_recruit():
    brain, _ = recruit()
    brain.tick(0.0, FAR, False, lambda r: NOBODY)
    st = brain.tick(0.1, FAR, True, lambda r: NOBODY, bump_bearing=math.pi / 2)
    assert st.outcome is None and st.v > 0 and brain.replans == 0 and brain.path is not None


def test_a_lasting_contact_ahead_counts_once():
    brain, _ = recruit()
    for k in range(2 * CFG.max_replans):  # a contact ahead for many ticks
        st = brain.tick(0.1 * k, FAR, True, lambda r: NOBODY, bump_bearing=0.0)
        assert st.outcome is None
    assert brain.replans == 1
    brain.tick(1.2, FAR, False, lambda r: NOBODY)
    brain.tick(1.3, FAR, True, lambda r: NOBODY, bump_bearing=0.2)  # a new contact
    assert brain.replans == 2


def test_a_path_that_ends_just_off_the_docking_line_docks_from_there():
    brain, _ = recruit()
    # 1.5 behind the goal on the docking normal, 0.05 to the side, facing the organism
    start = (13.5, 10.05, math.pi)
    brain.tick(0.0, start, False, lambda r: NOBODY)
    assert brain.phase in DOCK_PHASES  # Docking: a graze beside a module no longer counts
    brain_far, _ = recruit()
    brain_far.tick(0.0, (13.5, 10.5, math.pi), False, lambda r: NOBODY)
    assert brain_far.phase == "follow"  # farther off the line it drives the segment


def test_a_recruit_told_to_turn_that_does_not_move_replans():
    brain, planner = recruit()
    wedged = (16.0, 13.0, 0.0)  # facing away from the goal: it must turn first
    t, st = 0.0, None
    while t < CFG.stall_time + 0.5:
        st = brain.tick(t, wedged, False, lambda r: NOBODY)
        t = round(t + 0.1, 9)
    assert st is not None and brain.replans == 1 and planner.calls >= 2
    cfg = DamConfig(approach="se2", max_replans=0)
    brain, _ = recruit(cfg)
    t = 0.0
    while st.outcome is None and t < 10.0:
        st = brain.tick(t, wedged, False, lambda r: NOBODY)
        t = round(t + 0.1, 9)
    assert st.outcome == "fail" and st.reason == "blocked: wedged"


def test_a_turn_to_the_docking_side_that_does_not_turn_replans():
    """At the pre-dock vertex a module docked since the plan may leave no room to turn: the
    recruit plans again after stall_time instead of turning until the approach times out."""
    brain, planner = recruit()
    predock = (13.0, 10.0, math.pi / 2)  # on the docking line, facing +y: must turn to -x
    brain.tick(0.0, predock, False, lambda r: NOBODY)
    assert brain.phase == "face"
    t = 0.1
    while brain.phase == "face" and t < 10.0:
        st = brain.tick(t, predock, False, lambda r: NOBODY)
        assert st.outcome is None and (st.w != 0.0 or brain.phase != "face")
        t = round(t + 0.1, 9)
    assert CFG.stall_time <= t < CFG.stall_time + 0.5
    assert brain.replans == 1 and planner.calls == 1 and brain.path is None


def test_a_drive_in_pressed_off_the_docking_line_backs_out_and_plans_again():
    """A recruit pushed sideways on its way in (a neighbour's recruit brushed it) ends at the
    docking face off the line: pushing on cannot mend that, so after stall_time without
    moving it plans again (word seed 0 lost 60 s twice this way)."""
    brain, planner = recruit()
    t = 0.0
    while brain.phase != "drive_in" and t < 1.0:  # at the goal, facing in
        brain.tick(t, (12.0, 10.0, math.pi), False, lambda r: NOBODY)
        t = round(t + 0.1, 9)
    assert brain.phase == "drive_in"
    pressed = (11.05, 10.35, math.pi)  # at the face, 0.35 off the docking line
    t0, st = t, None
    while brain.phase == "drive_in" and t < 10.0:
        st = brain.tick(t, pressed, False, lambda r: NOBODY)
        assert st.outcome is None and (st.v > 0.0 or brain.phase != "drive_in")  # told to move
        t = round(t + 0.1, 9)
    assert CFG.stall_time <= t - t0 < CFG.stall_time + 0.5
    assert brain.phase == "follow" and brain.replans == 1 and brain.path is None
    brain.tick(t, pressed, False, lambda r: NOBODY)
    assert planner.calls == 2 and brain.path is not None  # planned again from where it is


def test_organism_modules_beside_the_path_do_not_block_it():
    # A lane flush beside a docked module passes 1.0 from its centre, inside path_clearance:
    # the range sensor reports the module, but the path was planned around its cell.
    brain, _ = recruit()
    module = (12.0, 11.0)  # beside the path's lane x = 13, 1.0 from it
    brain.beacon = dataclasses.replace(brain.beacon, organism=((10.0, 10.0), module))
    brain.path = np.array([[13.0, 12.0], [13.0, 10.0], [12.0, 10.0]])
    pose = (13.0, 12.0, -math.pi / 2)
    assert not brain._blocked_ahead(pose, lambda r: np.array([module]))
    # A free robot at the same distance does block it.
    assert brain._blocked_ahead(pose, lambda r: np.array([[14.0, 10.5]]))


class Recorder:
    """A planner that records what it was asked to plan around, and drives straight."""

    def __init__(self) -> None:
        self.cells: list[tuple[float, float]] = []
        self.robots: np.ndarray | None = None

    def plan(self, start, goal, *, blocked_cells=(), robots=None, **kw):
        self.cells = [tuple(map(float, c)) for c in np.asarray(blocked_cells).reshape(-1, 2)]
        self.robots = robots
        return np.array([start[:2], goal[:2]])


def test_modules_docked_since_the_beacon_are_planned_as_cells_not_robots():
    # The beacon's organism is the recruiter alone; a module docked beside the goal since
    # then is reported by the range sensor as a module (it answers with its own IR): the
    # planner gets its lattice cell, and it is not one of the robots to avoid.
    planner = Recorder()
    brain = RecruitBrain(3, beacon(), CFG, 0.0, planner)
    module = np.array([[11.0, 11.01]])  # docked at (11, 11), a hair of sensor error
    robot = np.array([[15.0, 15.0]])
    both = np.concatenate([module, robot])
    brain.tick(0.0, FAR, False, lambda r: both, modules=lambda r: module)
    assert (11.0, 11.0) in planner.cells and (10.0, 10.0) in planner.cells
    assert planner.robots is not None and np.array_equal(planner.robots, robot)
    # Without the module reading the module is one more robot to avoid.
    planner = Recorder()
    RecruitBrain(3, beacon(), CFG, 0.0, planner).tick(0.0, FAR, False, lambda r: both)
    assert planner.cells == [(10.0, 10.0)] and len(planner.robots) == 2



class RobotsInTheWay:
    """A planner that finds no path while it is given robots to avoid (the goal blocked by
    them), and a straight one without; ``closed``: none either way (the organism)."""

    def __init__(self, closed: bool = False) -> None:
        from shapec.sim.footprint import PlanStatus

        self.closed = closed
        self.last_status = PlanStatus.EXACT
        self.blocked = PlanStatus.GOAL_BLOCKED

    def plan(self, start, goal, *, robots=None, **kw):
        if robots is not None or self.closed:
            self.last_status = self.blocked
            return None
        return np.array([start[:2], goal[:2]])


def test_a_goal_blocked_by_robots_is_waited_out_for_a_while_and_by_the_organism_is_not():
    def outcome(planner: RobotsInTheWay) -> tuple[str | None, float]:
        brain = RecruitBrain(3, beacon(), CFG, 0.0, planner)
        on_goal = np.array([[12.3, 10.2]])  # a free robot standing on the goal (12, 10)
        t = 0.0
        for tick in range(400):
            t = tick * CFG.control_period
            step = brain.tick(t, FAR, False, lambda r: on_goal)
            if step.outcome == "fail":
                return step.reason, t
        return None, t

    quick = (CFG.max_replans + 2) * CFG.replan_interval
    why, t = outcome(RobotsInTheWay())  # the robot may move on: waited out, then counted
    assert why == "no approach path (goal_blocked)"
    assert CFG.robot_wait <= t <= CFG.robot_wait + quick
    why, t = outcome(RobotsInTheWay(closed=True))  # closed in by the organism: at once
    assert why == "no approach path (goal_blocked)" and t <= quick


def test_a_recruit_does_not_push_a_free_robot_into_its_docking_slot():
    """Docking ignores bumps, so driving in with a free robot ahead would push it into the
    slot, where a square pushed in sideways is trapped for good (a 40 x 40 block lost 91
    modules behind one): the recruit stands, then backs out and plans again."""
    brain, _ = recruit()
    brain._goto("drive_in", 0.0)
    on_line = (12.0, 10.0, math.pi)  # on the docking normal, 1 from the dock pose, facing it
    ahead = np.array([[11.1, 10.05]])  # a free robot between the recruit and the dock pose
    st = brain.tick(0.0, on_line, False, lambda r: ahead)
    assert (st.v, st.w, st.outcome) == (0.0, 0.0, None) and brain.phase == "drive_in"
    t = 0.0
    while brain.phase == "drive_in" and t < CFG.stall_time + 1.0:
        t += 0.1
        brain.tick(t, on_line, False, lambda r: ahead)
    assert brain.phase == "follow" and brain.replans == 1 and brain.path is None
    beside = np.array([[12.0, 11.0]])  # beside the recruit, not ahead: it drives in
    clear, _ = recruit()
    clear._goto("drive_in", 0.0)
    st = clear.tick(0.0, on_line, False, lambda r: beside)
    assert st.v > 0.0 and clear.phase == "drive_in"
