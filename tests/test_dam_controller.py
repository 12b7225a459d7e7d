"""DAM controller transitions on hand-built sensor readings and messages (no world)."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from shapec.compiler.dam import edited_plan_slices, plan_list
from shapec.compiler.ir import build
from shapec.dsl.tree import TreeNode as T
from shapec.formers.dam.brain import (
    CALLING,
    ENGAGED,
    INVITED,
    LOCKING,
    WAITING,
    Effects,
    ModuleBrain,
)
from shapec.formers.dam.config import DamConfig
from shapec.formers.dam.controller import SensorFrame, State, SwarmController
from shapec.formers.dam.geometry import side_geometry, to_robot_frame
from shapec.formers.dam.messages import Beacon, BusKind, BusMessage, Kind, SwarmMessage
from shapec.formers.dam.reconfig import common_subtree
from shapec.formers.dam.recruit import RecruitBrain
from shapec.formers.dam.streams import Streams
from shapec.lattice import wrap, wrap_array
from shapec.sim import sensing

CFG = DamConfig(approach="pcontrol", recruit="sequential")  # the harness resolves "auto"


def frame(
    poses, *, near=None, wall=None, module=None, bumped=None, locked=None, others=()
) -> SensorFrame:
    poses = np.asarray(poses, dtype=float)
    n = len(poses)
    nd, nb = near if near is not None else (np.full(n, np.inf), np.zeros(n))
    wd, wb = wall if wall is not None else (np.full(n, 10.0), np.zeros(n))
    md, mb = module if module is not None else (np.full(n, np.inf), np.zeros(n))
    pts = np.asarray(others, dtype=float).reshape(-1, 2)
    return SensorFrame(
        pose=poses, near_dist=np.asarray(nd, float), near_bearing=np.asarray(nb, float),
        wall_dist=np.asarray(wd, float), wall_bearing=np.asarray(wb, float),
        module_dist=np.asarray(md, float), module_bearing=np.asarray(mb, float),
        bumped=np.zeros(n, bool) if bumped is None else np.asarray(bumped),
        bump_bearing=np.zeros(n), locked=np.zeros((n, 4), bool) if locked is None else locked,
        scan=lambda i, r: pts,
    )  # fmt: skip


def swarm(n: int, cfg: DamConfig = CFG) -> SwarmController:
    return SwarmController(n, cfg, Streams(np.random.default_rng(1), n))


def beacon(recruiter: int = 0, x: float = 10.0, y: float = 10.0, side: int = 1) -> Beacon:
    face, normal, goal, dock = side_geometry(x, y, 0, side, 1.0)
    return Beacon(recruiter, side, face, normal, goal, dock, (1, 0), 3, ((x, y),))


# ---------------------------------------------------------------- Flocking and Recover
def test_flocking_turns_away_from_a_robot_ahead_only():
    ctrl = swarm(2)
    f = frame([[5, 5, 0], [15, 5, 0]], near=([2.0, 2.0], [0.3, math.pi]))
    act = ctrl.step(0.0, 0, f, {}, {})
    assert ctrl.state[0] == State.RECOVER  # robot ahead, 2 sizes away
    assert ctrl.state[1] == State.FLOCKING  # the other one is behind it
    assert act.w[0] < 0  # obstacle on the left: turn right
    assert act.v[1] == pytest.approx(CFG.flock_speed)


def test_wall_and_bump_send_flocking_to_recover():
    ctrl = swarm(3)
    f = frame([[0.8, 5, math.pi], [5, 5, 0], [9, 9, 0]],
              wall=([0.8, 10, 10], [0.0, 0, 0]), bumped=[False, True, False])  # fmt: skip
    ctrl.step(0.0, 0, f, {}, {})
    assert list(ctrl.state) == [State.RECOVER, State.RECOVER, State.FLOCKING]


def test_recover_returns_to_flocking_once_clear():
    ctrl = swarm(1)
    ctrl.step(0.0, 0, frame([[5, 5, 0]], near=([1.5], [0.0])), {}, {})
    assert ctrl.state[0] == State.RECOVER
    ctrl.step(0.1, 1, frame([[5, 5, 0]]), {}, {})
    assert ctrl.state[0] == State.RECOVER  # recover_min not yet over
    ctrl.step(CFG.recover_min + 0.05, 5, frame([[5, 5, 0]]), {}, {})
    assert ctrl.state[0] == State.FLOCKING


def test_recover_backs_off_before_turning_when_bumped_ahead():
    # Pressed against something ahead a square cannot turn: it reverses straight first.
    cfg = DamConfig(approach="pcontrol", recover_backoff=0.5)
    ctrl = swarm(2, cfg)
    f = frame([[5, 5, 0], [9, 9, 0]], bumped=[True, True])
    f.bump_bearing[:] = [0.1, math.pi]  # robot 0 touches ahead, robot 1 behind
    act = ctrl.step(0.0, 0, f, {}, {})
    assert list(ctrl.state) == [State.RECOVER, State.RECOVER]
    assert act.v[0] < 0 and act.w[0] == 0.0  # backing straight off
    assert act.v[1] > 0 and act.w[1] != 0.0  # turning away as usual
    act = ctrl.step(0.3, 3, frame([[5, 5, 0], [9, 9, 0]]), {}, {})
    assert act.v[0] < 0  # still within the back-off
    act = ctrl.step(0.6, 6, frame([[5, 5, 0], [9, 9, 0]], near=([1.5, 9], [0.0, 0])), {}, {})
    assert ctrl.state[0] == State.RECOVER and act.v[0] > 0 and act.w[0] != 0.0  # now turns


def test_recover_turns_for_recover_min_after_its_back_off_even_with_nothing_ahead():
    # At a notch's mouth the surface it bumped is out of reach once backed off: it must turn
    # anyway, or it drives straight back in (Hshape, 10 robots, seed 28: 150 s at the notch).
    cfg = DamConfig(approach="pcontrol", recover_backoff=0.5, recover_min=0.4)
    ctrl = swarm(1, cfg)
    f = frame([[5, 5, 0]], bumped=[True])
    f.bump_bearing[:] = [0.0]
    ctrl.step(0.0, 0, f, {}, {})
    act = ctrl.step(0.5, 5, frame([[5, 5, 0]]), {}, {})  # backed off; nothing sensed
    assert ctrl.state[0] == State.RECOVER and act.v[0] > 0 and act.w[0] != 0.0
    ctrl.step(0.8, 8, frame([[5, 5, 0]]), {}, {})
    assert ctrl.state[0] == State.RECOVER  # 0.3 s of turning: not yet recover_min
    ctrl.step(1.0, 10, frame([[5, 5, 0]]), {}, {})
    assert ctrl.state[0] == State.FLOCKING


def test_flocking_follows_a_wall_it_turned_away_from():
    # Robots driving at the west wall turn away in Recover, then keep the wall beside them at
    # wall_follow_distance for their random follow time, sensing only their own distance and
    # bearing to it (the thesis' kinematics integrated here, the wall sensed by shapec.sim).
    cfg = DamConfig(approach="pcontrol", recruit="sequential", wall_follow=5.0)
    n = 12
    poses = np.column_stack([np.full(n, 6.0), np.linspace(15, 35, n), np.full(n, math.pi - 0.4)])
    poses[::2, 2] = -math.pi + 0.4  # half of them come in from the other side
    ctrl = swarm(n, cfg)
    followed = np.zeros(n)  # seconds spent following, over all episodes
    since = np.zeros(n)  # seconds into the current follow episode
    until = ctrl.follow_until.copy()
    for tick in range(120):
        t = round(tick * cfg.control_period, 9)
        wd, wb = sensing.wall_distance(poses, 50.0, 50.0)
        act = ctrl.step(t, tick, frame(poses, wall=(wd, wb)), {}, {})
        since = np.where(ctrl.follow_until != until, 0.0, since)
        until = ctrl.follow_until.copy()
        following = (ctrl.state == State.FLOCKING) & (t < until)
        band = (wd > cfg.wall_reaction) & (wd < 2.0 * cfg.wall_follow_distance)
        assert not np.any(following & ~band & (since > 1.0))  # once on it, it stays beside
        since += np.where(following, cfg.control_period, 0.0)
        followed += np.where(following, cfg.control_period, 0.0)
        poses[:, 0] += act.v * np.cos(poses[:, 2]) * cfg.control_period
        poses[:, 1] += act.v * np.sin(poses[:, 2]) * cfg.control_period
        poses[:, 2] = wrap_array(poses[:, 2] + act.w * cfg.control_period)
    assert np.count_nonzero(followed > 2.0) >= n // 2  # most drove along it for seconds
    # Without wall following they leave it at once, drifting by their random turns only.
    plain = swarm(1, dataclasses.replace(cfg, wall_follow=0.0))
    plain.step(0.0, 0, frame([[1.0, 20, math.pi]], wall=([1.0], [0.0])), {}, {})
    assert plain.state[0] == State.RECOVER
    act = plain.step(1.0, 10, frame([[1.6, 20, math.pi / 2]], wall=([1.6], [math.pi / 2])), {}, {})
    assert plain.state[0] == State.FLOCKING and abs(act.w[0]) <= cfg.flock_turn


def test_a_robot_turning_from_a_robot_does_not_follow_it():
    ctrl = swarm(1, DamConfig(approach="pcontrol", wall_follow=5.0))
    ctrl.step(0.0, 0, frame([[5, 5, 0]], near=([1.5], [0.2])), {}, {})
    assert ctrl.state[0] == State.RECOVER
    ctrl.step(1.0, 10, frame([[5, 5, 0]], wall=([1.6], [math.pi / 2])), {}, {})
    assert ctrl.state[0] == State.FLOCKING and ctrl.follow_until[0] < 1.0


def test_a_robot_turning_from_an_organism_module_does_not_follow_it():
    # A docked module is avoided like a wall, but only passive walls are followed afterwards:
    # robots running along the organism would stand in the lanes its recruits drive in.
    cfg = DamConfig(approach="pcontrol", wall_follow=5.0)
    ctrl = swarm(2, cfg)
    ahead = ([0.8, 10.0], [0.1, 0.0])
    f = frame([[5, 5, 0], [15, 5, 0]], module=ahead, wall=([10.0, 0.8], [0.0, 0.1]))
    ctrl.step(0.0, 0, f, {}, {})
    assert list(ctrl.state) == [State.RECOVER, State.RECOVER]  # both turn away
    assert not ctrl.by_wall[0] and ctrl.by_wall[1]
    beside = frame([[5, 5, 0], [15, 5, 0]], module=([1.6, 10.0], [math.pi / 2, 0.0]),
                   wall=([10.0, 1.6], [0.0, math.pi / 2]))  # fmt: skip
    act = ctrl.step(1.0, 10, beside, {}, {})
    assert list(ctrl.state) == [State.FLOCKING, State.FLOCKING]
    assert ctrl.follow_until[0] < 1.0  # the module is not followed
    assert ctrl.follow_until[1] > 1.0  # the wall is, for a random time
    assert abs(act.w[0]) <= cfg.flock_turn


def test_expelling_pushes_a_flocking_robot_into_recover():
    ctrl = swarm(2)
    msg = SwarmMessage(Kind.EXPELLING, 1, (6.0, 6.0), CFG.expel_range)
    ctrl.step(0.0, 0, frame([[5, 5, 0], [6, 6, 0]]), {0: [msg]}, {})
    assert ctrl.state[0] == State.RECOVER
    assert ctrl.recover_dir[0] == -1.0  # sender on the left: turn right


def test_beacon_gets_a_candidate_answer_and_invitation_starts_locate_beacon():
    ctrl = swarm(2)
    b = beacon(recruiter=1)
    call = SwarmMessage(Kind.RECRUITMENT, 1, b.point, 7.0, recruiter=1, beacon=b)
    act = ctrl.step(0.0, 0, frame([[14, 10, 0], [10, 10, 0]]), {0: [call]}, {})
    assert ctrl.state[0] == State.FLOCKING
    (answer,) = act.swarm
    assert answer.kind == Kind.CANDIDATE and answer.to == 1 and answer.side == 1
    invite = SwarmMessage(Kind.RECRUITMENT, 1, b.point, 12.0, to=0, recruiter=1, beacon=b)
    act = ctrl.step(0.1, 1, frame([[14, 10, 0], [10, 10, 0]]), {0: [invite]}, {})
    assert ctrl.state[0] == State.LOCATE_BEACON
    assert [m.kind for m in act.swarm] == [Kind.IN_RANGE]
    assert ctrl.recruit_attempts == 1


def test_collision_in_locate_beacon_restarts_the_recruit():
    ctrl = swarm(2)
    b = beacon(recruiter=1)
    ctrl.recruits[0] = RecruitBrain(0, b, CFG, 0.0)
    ctrl.state[0] = State.LOCATE_BEACON
    act = ctrl.step(0.1, 1, frame([[14, 10, 0], [10, 10, 0]], bumped=[True, False]), {}, {})
    assert ctrl.state[0] == State.RECOVER
    (restart,) = [m for m in act.swarm if m.kind == Kind.RESTART]
    assert restart.to == 1 and restart.side == 1
    assert 0 not in ctrl.recruits


# ---------------------------------------------------------------- the approach itself
def drive(brain: RecruitBrain, pose, steps: int = 3000, dt: float = 0.1):
    """Integrate the thesis' kinematics (Euler) under the recruit's own commands."""
    x, y, phi = pose
    phases = []
    for k in range(steps):
        st = brain.tick(k * dt, (x, y, phi), False, lambda r: np.zeros((0, 2)))
        if not phases or phases[-1] != brain.phase:
            phases.append(brain.phase)
        if st.outcome:
            return st, (x, y, phi), phases
        x += st.v * math.cos(phi) * dt
        y += st.v * math.sin(phi) * dt
        phi = wrap(phi + st.w * dt)
    raise AssertionError(f"approach did not finish: {phases}")


def test_thesis_controller_goes_turn_navigate_axis_moves_face_dock():
    b = beacon()
    brain = RecruitBrain(3, b, CFG, 0.0)
    st, pose, phases = drive(brain, (17.0, 14.0, -2.0))
    assert st.outcome == "ready"
    assert phases == ["turn", "navigate", "align_x", "align_y", "face", "drive_in", "wait_lock"]
    along, lateral = to_robot_frame(pose, b.dock[0], b.dock[1])
    assert math.hypot(along, lateral) <= CFG.dock_tolerance * 1.5
    assert abs(wrap(pose[2] - b.dock[2])) <= CFG.dock_angle_tolerance


def test_docking_ignores_bumps_but_locate_beacon_does_not():
    b = beacon()
    brain = RecruitBrain(3, b, CFG, 0.0)
    brain.phase = "drive_in"
    st = brain.tick(1.0, (b.goal[0], b.goal[1], b.dock[2]), True, lambda r: np.zeros((0, 2)))
    assert st.outcome is None and st.v > 0
    brain.phase = "navigate"
    st = brain.tick(1.1, (15.0, 15.0, 0.0), True, lambda r: np.zeros((0, 2)))
    assert st.outcome == "fail"


class StraightPlanner:
    def __init__(self) -> None:
        self.calls = 0

    def plan(self, start, goal, **kw):
        self.calls += 1
        return np.array([start[:2], goal[:2]])


def test_planned_approach_follows_the_path_and_docks():
    cfg = DamConfig(approach="ompl")
    planner = StraightPlanner()
    brain = RecruitBrain(3, beacon(), cfg, 0.0, planner)
    st, _, phases = drive(brain, (18.0, 13.0, 2.0))
    assert st.outcome == "ready" and planner.calls == 1
    assert phases[0] == "follow" and "face" in phases and phases[-1] == "wait_lock"


def test_planned_approach_gives_up_when_no_path_exists():
    class Never:
        def plan(self, *a, **k):
            return None

    cfg = DamConfig(approach="ompl", max_replans=2)
    brain = RecruitBrain(3, beacon(), cfg, 0.0, Never())
    outcome = None
    for k in range(100):
        st = brain.tick(k * 0.1, (18.0, 13.0, 0.0), False, lambda r: np.zeros((0, 2)))
        if st.outcome:
            outcome = st
            break
    assert outcome is not None and outcome.outcome == "fail"
    assert "no approach path" in outcome.reason


# ---------------------------------------------------------------- the organism side
def cross():
    return build("cross", T((("F", T()), ("R", T((("M", T()),))), ("B", T((("M", T()),))),
                             ("L", T()))))  # fmt: skip


def seed_brain(cfg: DamConfig = CFG) -> ModuleBrain:
    return ModuleBrain(0, 0, (0, 0), 0, cfg, (10.0, 10.0, math.pi / 2))


def test_sequential_recruitment_session_from_call_to_welcome():
    org = cross()
    brain = seed_brain()
    fx = Effects()
    brain.take_token(0, tuple(plan_list(org)), 0.0, fx)
    (sess,) = brain.sessions.values()
    assert sess.letter == "F" and sess.phase == CALLING and sess.new_org == 1
    fx = Effects()
    brain.tick(0.0, fx)
    (call,) = fx.swarm
    assert call.kind == Kind.RECRUITMENT and call.to is None and call.range == CFG.recruit_range
    for robot in (7, 4, 9):  # candidates are asked by ascending ID
        brain.on_swarm(SwarmMessage(Kind.CANDIDATE, robot, (0, 0), 12, to=0, recruiter=0,
                                    side=0), 0.1, fx)  # fmt: skip
    fx = Effects()
    brain.tick(0.1, fx)
    assert sess.phase == INVITED and sess.invitee == 4 and fx.swarm[0].to == 4
    brain.on_swarm(SwarmMessage(Kind.IN_RANGE, 4, (0, 0), 12, recruiter=0, side=0), 0.2, fx)
    assert sess.phase == ENGAGED and brain.attempts == 1
    fx = Effects()
    brain.tick(0.3, fx)
    assert not fx.swarm  # the beacon is off while the recruit approaches
    brain.on_swarm(SwarmMessage(Kind.DOCKING_READY, 4, (0, 0), 12, to=0, recruiter=0, side=0),
                   5.0, fx)  # fmt: skip
    assert sess.phase == LOCKING and fx.locks == [(4, 0, 0, (0, 1), 2)]
    fx = Effects()
    brain.confirm_lock(0, 4, True, 5.1, fx)
    kinds = [m.kind for m in fx.bus]
    assert kinds == [BusKind.WELCOME, BusKind.JOINED]
    assert fx.bus[0].to == 4 and fx.bus[0].org_id == 1 and fx.bus[0].cell == (0, 1)
    assert brain.children[0] == 4
    assert next(iter(brain.sessions.values())).letter == "R"  # on to the next own side


def test_failed_recruit_makes_the_recruiter_wait():
    brain = seed_brain()
    brain.take_token(0, tuple(plan_list(cross())), 0.0, Effects())
    sess = brain.sessions[0]
    sess.phase, sess.invitee = INVITED, 5
    fx = Effects()
    brain.on_swarm(SwarmMessage(Kind.IN_RANGE, 5, (0, 0), 12, recruiter=0, side=0), 1.0, fx)
    brain.on_swarm(SwarmMessage(Kind.RESTART, 5, (0, 0), 12, to=0, recruiter=0, side=0), 2.0, fx)
    assert sess.phase == WAITING
    fx = Effects()
    brain.tick(2.0 + CFG.recruit_wait - 0.1, fx)
    assert sess.phase == WAITING and not fx.swarm
    brain.tick(2.0 + CFG.recruit_wait + 0.1, fx)
    assert sess.phase == CALLING and fx.swarm


@pytest.mark.parametrize("shape", ["cross", "branchy"])
def test_token_split_matches_the_edited_plan_slices(shape):
    org = cross() if shape == "cross" else build("b", T((("R", T((("L", T((("M", T()),))),
        ("R", T()), ("M", T((("L", T()),))))),), ("L", T((("M", T()),))))))  # fmt: skip
    plan = tuple(plan_list(org))
    slices = edited_plan_slices(org)

    def expand(mid: int, start: int, entries) -> None:
        brain = ModuleBrain(
            mid,
            mid,
            org.modules[mid].cell,
            org.modules[mid].heading,
            CFG,
            (0, 0, 0),
            parent=None if mid == 0 else org.modules[mid].parent,
        )
        brain.plan_start, brain.plan = start, entries
        for child, s, sub in brain._split_children():
            a, b = slices[child]
            assert (s, sub) == (a, plan[a:b]) or (not sub and a == b)
            expand(child, s, sub)

    expand(0, 0, plan)


def test_parallel_seed_recruits_all_its_sides_at_once():
    cfg = DamConfig(recruit="parallel")
    brain = seed_brain(cfg)
    from shapec.compiler.dam import sequence

    brain.start_branch(tuple(sequence(cross())), 0.0, Effects())
    assert sorted(brain.sessions) == [0, 1, 2, 3]
    ids = sorted(s.new_org for s in brain.sessions.values())
    assert len(set(ids)) == 4 and all(1 <= i < 7 for i in ids)


def test_disassembly_leaf_undocks_backs_off_and_says_undocked():
    ctrl = swarm(2)
    seed = seed_brain()
    leaf = ModuleBrain(1, 1, (0, 1), 2, CFG, (10.0, 11.0, -math.pi / 2), parent=0)
    ctrl.add_module(seed)
    ctrl.add_module(leaf)
    locked = np.zeros((2, 4), bool)
    locked[0, 0] = locked[1, 0] = True
    leave = BusMessage(BusKind.LEAVE, 0, None, leaving=frozenset({1}))
    act = ctrl.step(0.0, 0, frame([[10, 10, 1.57], [10, 11, -1.57]], locked=locked), {},
                    {1: [leave]})  # fmt: skip
    assert act.unlocks == [1] and ctrl.state[1] == State.DISASSEMBLY
    act = ctrl.step(0.1, 1, frame([[10, 10, 1.57], [10, 11.2, -1.57]]), {}, {})
    assert act.v[1] < 0  # backing away from the parent
    act = ctrl.step(2.0, 20, frame([[10, 10, 1.57], [10, 12.6, -1.57]]), {}, {})
    assert ctrl.state[1] == State.FLOCKING
    (gone,) = act.swarm
    assert gone.kind == Kind.UNDOCKED and gone.to == 0 and gone.org_id == 1


def test_a_module_with_two_docked_neighbours_waits_to_leave():
    ctrl = swarm(3)
    mid = ModuleBrain(1, 1, (1, 0), 3, CFG, (11.0, 10.0, math.pi), parent=0)
    ctrl.add_module(mid)
    locked = np.zeros((3, 4), bool)
    locked[1, 0] = locked[1, 2] = True
    leave = BusMessage(BusKind.LEAVE, 0, None, leaving=frozenset({1, 2}))
    act = ctrl.step(0.0, 0, frame([[10, 10, 0], [11, 10, math.pi], [12, 10, math.pi]],
                                  locked=locked), {}, {1: [leave]})  # fmt: skip
    assert act.unlocks == [] and ctrl.state[1] == State.IN_ORGANISM


def test_common_rooted_subtree():
    a = cross()
    line = build("line", T((("R", T((("M", T((("M", T()),))),))),)))
    kept = common_subtree(a, line)
    assert kept == {0: 0, 2: 1, 5: 2}


def test_streams_are_per_robot_and_reproducible():
    s1 = Streams(np.random.default_rng(3), 4)
    s2 = Streams(np.random.default_rng(3), 4)
    a = np.stack([s1.column(t).copy() for t in range(1000)])
    b = np.stack([s2.column(t).copy() for t in range(1000)])
    assert np.array_equal(a, b)
    assert not np.array_equal(a[:, 0], a[:, 1])


def test_alignment_emits_expelling_and_docking_ready_goes_to_the_recruiter():
    ctrl = swarm(2)
    b = beacon(recruiter=1)
    brain = RecruitBrain(0, b, CFG, 0.0)
    brain.phase = "align_x"
    ctrl.recruits[0] = brain
    ctrl.state[0] = State.ALIGNMENT
    act = ctrl.step(0.1, 1, frame([[b.goal[0] + 1.0, b.goal[1] + 1.0, 0.0], [10, 10, 0]]), {}, {})
    assert ctrl.state[0] == State.ALIGNMENT
    assert [m.kind for m in act.swarm] == [Kind.EXPELLING]
    brain.phase = "drive_in"
    act = ctrl.step(0.2, 2, frame([[b.dock[0], b.dock[1], b.dock[2]], [10, 10, 0]]), {}, {})
    assert ctrl.state[0] == State.DOCKING
    (ready,) = act.swarm
    assert ready.kind == Kind.DOCKING_READY and ready.to == 1 and ready.side == b.side


def test_organism_points_follow_every_change_of_the_map() -> None:
    """The beacon's organism points are computed once per change of the module's map: the
    same tuple while nothing changes, a new one after a join, a leave or a new map."""
    brain = ModuleBrain(robot=1, org_id=0, cell=(0, 0), heading=0, cfg=DamConfig(),
                        pose=(5.0, 5.0, 0.0))  # fmt: skip
    first = brain.organism_points()
    assert first == ((5.0, 5.0),) and brain.organism_points() is first
    brain.on_bus(BusMessage(BusKind.JOINED, 2, None, org_id=1, cell=(1, 0)), 0.0, Effects())
    assert brain.organism_points() == ((5.0, 5.0), (6.0, 5.0))
    brain.on_bus(BusMessage(BusKind.LEFT, 2, None, org_id=1, cell=(1, 0)), 0.0, Effects())
    assert brain.organism_points() == ((5.0, 5.0),)
    brain.members = {(0, 0): 0, (0, -1): 3}
    assert brain.organism_points() == ((5.0, 5.0), (5.0, 4.0))
