"""The sensor models runs use, on hand-built poses and against brute force."""

from __future__ import annotations

import math

import numpy as np
import pytest

from shapec.sim import sensing


def _brute(poses: np.ndarray, radius: float, docked: np.ndarray):
    """Nearest free robot within radius (none for a module) and nearest organism surface,
    one robot at a time."""
    n = len(poses)
    out = np.full((4, n), np.inf)
    out[1] = out[3] = 0.0
    for i in range(n):
        for j in range(n):
            if i == j:
                continue
            d = math.dist(poses[i, :2], poses[j, :2])
            b = math.atan2(poses[j, 1] - poses[i, 1], poses[j, 0] - poses[i, 0]) - poses[i, 2]
            b = (b + math.pi) % (2 * math.pi) - math.pi
            if docked[j] and d - 0.5 < out[2, i]:
                out[2, i], out[3, i] = d - 0.5, b
            if not docked[i] and not docked[j] and d <= radius and d < out[0, i]:
                out[0, i], out[1, i] = d, b
    return out


def test_proximity_on_hand_built_poses() -> None:
    poses = np.array([[0.0, 0.0, 0.0], [2.0, 0.0, 0.0], [0.0, 1.0, math.pi / 2], [9, 9, 0]])
    docked = np.array([False, False, True, False])
    near_d, near_b, org_d, org_b = sensing.proximity(poses, 3.0, docked)
    # Robot 2 is docked: no free robot senses it, and a module takes no free-robot reading.
    assert near_d.tolist() == [2.0, 2.0, math.inf, math.inf]
    assert near_b[0] == pytest.approx(0.0)  # robot 1 straight ahead of robot 0
    assert abs(near_b[1]) == pytest.approx(math.pi)  # and robot 0 behind robot 1
    assert org_d[0] == pytest.approx(0.5)  # the module's centre 1 away, its surface 0.5
    assert org_b[0] == pytest.approx(math.pi / 2)  # to the left
    assert org_d[2] == math.inf  # a module does not sense itself
    assert near_b[3] == 0.0


@pytest.mark.parametrize("n", [30, sensing.PAIRWISE_MAX + 20])
def test_proximity_matches_brute_force(n: int) -> None:
    """Both implementations behind ``proximity`` (N x N matrix; k-d tree above PAIRWISE_MAX)."""
    rng = np.random.default_rng(4)
    side = math.sqrt(n) * 2.0
    poses = np.column_stack([rng.uniform(0, side, (n, 2)), rng.uniform(-3, 3, n)])
    docked = rng.random(n) < 0.2
    got = np.array(sensing.proximity(poses, 2.5, docked))
    assert got == pytest.approx(_brute(poses, 2.5, docked))
    # The matrix and the tree agree with each other too.
    tree = sensing.nearest(poses, 2.5, ~docked), sensing.organism_distance(poses, docked)
    assert np.concatenate(tree) == pytest.approx(got)


@pytest.mark.parametrize("modules", [0, 1, 7, 39, 40])
def test_proximity_ties_on_the_lattice_go_to_the_smallest_id(modules: int) -> None:
    """Robots on lattice cells are often equally far from several others: the matrix picks
    the smallest robot id, as the one-by-one comparison does (also with no module, one module
    that senses no other, and every robot docked)."""
    rng = np.random.default_rng(modules)
    cells = rng.permutation(64)[:40]
    poses = np.column_stack([cells % 8, cells // 8, rng.uniform(-3, 3, 40)]).astype(float)
    docked = np.zeros(40, dtype=bool)
    docked[rng.permutation(40)[:modules]] = True
    got = np.array(sensing.pairwise(poses, 2.5, docked))
    assert got == pytest.approx(_brute(poses, 2.5, docked))


def test_beacon_half_disc() -> None:
    beacon = np.array([0.0, 0.5])
    normal = math.pi / 2  # the docking side faces +y
    robots = np.array(
        [[0.0, 4.0], [6.0, 0.6], [6.0, 0.4], [0.0, 7.6], [-3.0, 3.0], [0.0, -2.0], [6.9, 0.5]]
    )
    got = sensing.in_beacon_sector(robots, beacon, normal, 7.0, math.pi / 2)
    assert got.tolist() == [True, True, False, False, True, False, True]
    narrow = sensing.in_beacon_sector(robots, beacon, normal, 7.0, math.radians(30))
    assert narrow.tolist() == [True, False, False, False, False, False, False]
    assert bool(sensing.in_beacon_sector(np.array([0.0, 3.0]), beacon, normal, 7.0, math.pi / 2))


def test_wall_distance_and_bearing() -> None:
    poses = np.array([[1.0, 5.0, 0.0], [8.0, 9.5, 0.0], [5.0, 0.5, math.pi / 2]])
    d, b = sensing.wall_distance(poses, 10.0, 10.0)
    assert d.tolist() == [1.0, 0.5, 0.5]
    assert abs(b[0]) == pytest.approx(math.pi)  # west wall behind
    assert b[1] == pytest.approx(math.pi / 2)  # north wall to the left
    assert abs(b[2]) == pytest.approx(math.pi)  # facing north, south wall behind


def test_obstacle_distance() -> None:
    square = np.array([[4.0, 4.0], [6.0, 4.0], [6.0, 6.0], [4.0, 6.0]])
    poses = np.array([[1.0, 5.0, 0.0], [5.0, 5.0, 0.0], [7.0, 7.0, math.pi]])
    d, b = sensing.obstacle_distance(poses, [square])
    assert d == pytest.approx([3.0, 0.0, math.sqrt(2)])
    assert b[0] == pytest.approx(0.0)
    assert b[2] == pytest.approx(math.pi / 4)  # heading west, the corner is to its left
    d0, _ = sensing.obstacle_distance(poses, [])
    assert np.isinf(d0).all()


def test_range_sensor_tree_equals_measuring_every_robot() -> None:
    rng = np.random.default_rng(11)
    n = sensing.PAIRWISE_MAX + 150
    xy = rng.uniform(0, 60, (n, 2))
    xy[1] = xy[0] + (3.0, 4.0)  # exactly at range 5 of robot 0
    big = sensing.RangeSensor(xy)
    for i in range(0, n, 7):
        d = np.hypot(xy[:, 0] - xy[i, 0], xy[:, 1] - xy[i, 1])
        d[i] = np.inf
        assert np.array_equal(big.scan(i, 5.0), xy[d <= 5.0])
    assert any((big.scan(0, 5.0) == xy[1]).all(axis=1))


@pytest.mark.parametrize("n", [40, sensing.PAIRWISE_MAX + 150])
def test_range_sensor_tells_docked_modules_from_free_robots(n: int) -> None:
    rng = np.random.default_rng(12)
    xy = rng.uniform(0, 60, (n, 2))
    docked = rng.random(n) < 0.3
    sensor = sensing.RangeSensor(xy, docked=docked)
    for i in range(0, n, 5):
        d = np.hypot(xy[:, 0] - xy[i, 0], xy[:, 1] - xy[i, 1])
        d[i] = np.inf
        assert np.array_equal(sensor.scan(i, 6.0), xy[d <= 6.0])
        assert np.array_equal(sensor.modules(i, 6.0), xy[(d <= 6.0) & docked])
    assert len(sensing.RangeSensor(xy).modules(0, 60.0)) == 0  # no docked flags: none


@pytest.mark.parametrize("n", [2, 250, 3000])
def test_nearest_kernel_equals_the_tree_pairs(n: int) -> None:
    """The compiled cell-list kernel finds the k-d tree's nearest pairs bit for bit, exact
    ties (lattice points a size apart) and points on cell edges included."""
    rng = np.random.default_rng(n)
    side = math.sqrt(n / 0.04) + 5.0
    xy = rng.uniform(0.0, side, (n, 2))
    k = min(n // 2, 40)
    xy[:k] = np.round(xy[:k] / 2.5) * 2.5  # on the kernel's cell edges
    xy[k : 2 * k] = xy[:k] + np.array([1.0, 0.0])  # exact ties
    got = sensing._nearest_pairs(xy, 2.5)
    want = sensing._nearest_pairs_tree(xy, 2.5)
    for g, w in zip(got, want, strict=True):
        assert np.array_equal(g, w)
    assert len(got[0]) > 0


def _composed(poses, docked, normals, width, height):
    """The frame's readings as the separate functions compute them (the reference)."""
    near_d, near_b, org_d, org_b = sensing.proximity(poses, 2.5, docked)
    wall_d, wall_b = sensing.wall_distance(poses, width, height)
    bump_b = (np.arctan2(normals[:, 1], normals[:, 0]) - poses[:, 2] + math.pi) % (
        2 * math.pi
    ) - math.pi
    return near_d, near_b, org_d, org_b, wall_d, wall_b, bump_b


def _swarm(n: int, modules: int, seed: int):
    """n robots, the first ``modules`` docked on a lattice block (exact ties between them),
    a few free robots on lattice points and cell edges, some bumped (signed zeros too)."""
    rng = np.random.default_rng(seed)
    side = math.sqrt(n / 0.04)
    poses = np.column_stack(
        [rng.uniform(0.6, side - 0.6, (n, 2)), rng.uniform(-math.pi, math.pi, n)]
    )
    w = max(1, int(math.sqrt(modules)))
    cells = np.array([(k % w, k // w) for k in range(modules)], dtype=float).reshape(-1, 2)
    poses[:modules, :2] = cells + side / 2
    a, b = modules, min(n, modules + 20)
    c = min(n, b + 10)
    poses[a:b, :2] = np.round(poses[a:b, :2] / 2.5) * 2.5
    poses[b:c, :2] = poses[a : a + c - b, :2] + (1.0, 0.0)
    poses[-1, :2] = poses[0, :2] + (0.5, -3.0)  # equally far from two modules
    docked = np.zeros(n, dtype=bool)
    docked[:modules] = True
    normals = np.zeros((n, 2))
    hit = rng.random(n) < 0.1
    ang = rng.uniform(-math.pi, math.pi, n)
    normals[hit] = np.column_stack([np.cos(ang), np.sin(ang)])[hit]
    normals[1:5] = [(-0.0, 0.0), (0.0, -0.0), (-0.0, -0.0), (1.0, 0.0)]
    return poses, docked, normals, side


@pytest.mark.parametrize(
    ("n", "modules"),
    [(30, 0), (30, 1), (40, 9), (40, 40), (250, 0), (250, 1), (250, 5), (400, 60),
     (3000, 400), (1500, 1500)],
)  # fmt: skip
def test_frame_readings_equal_the_separate_sensors_bit_for_bit(n: int, modules: int) -> None:
    """The compiled frame (small swarms: every pair; large ones: cell lists over the free
    robots and over the modules; walls and bumps in the same pass) gives the separate
    functions' floats to the bit: no module, a lone module, lattice ties, the brute-force
    and the grid paths, every robot docked."""
    sensing.load_frame_kernels()  # small swarms use the kernels once they are loaded
    poses, docked, normals, side = _swarm(n, modules, n + modules)
    grid = sensing.ModuleGrid()
    for step in range(2):  # the module grid is kept, then rebuilt when a module moves
        got = sensing.frame_readings(poses, 2.5, docked, (side, side), normals, grid)
        want = _composed(poses, docked, normals, side, side)
        for g, w in zip(got, want, strict=True):
            assert np.array_equal(g.view(np.int64), w.view(np.int64))
        if modules:
            poses[modules - 1, :2] = (1.0, side - 1.0)
        poses[modules:, :2] += 0.3 * step


@pytest.mark.parametrize(("n", "modules"), [(30, 0), (30, 1), (40, 9), (40, 40), (10, 3)])
def test_the_numpy_frame_equals_the_separate_sensors_bit_for_bit(n: int, modules: int) -> None:
    """``frame_numpy`` (a small swarm's frame before the kernels are loaded: one (2, N, N) sum,
    one arctan2 and one wrap) gives the separate functions' floats to the bit."""
    poses, docked, normals, side = _swarm(n, modules, n + modules)
    for step in range(2):
        got = sensing.frame_numpy(poses, 2.5, docked, (side, side), normals)
        want = _composed(poses, docked, normals, side, side)
        for g, w in zip(got, want, strict=True):
            assert np.array_equal(np.ascontiguousarray(g).view(np.int64), w.view(np.int64))
        poses[modules:, :2] += 0.3 * step


def test_a_small_run_does_not_load_numba() -> None:
    """Up to PAIRWISE_MAX robots a fresh process keeps the numpy frame: numba's import and
    first load (about 0.5-1 s of CPU and 100 MB) cost more than a small run's frames save."""
    import subprocess
    import sys

    code = (
        "import sys\n"
        "from shapec.compiler.ir import build\n"
        "from shapec.dsl.tree import TreeNode\n"
        "from shapec.formers.dam.config import DamConfig\n"
        "from shapec.formers.dam.harness import Harness\n"
        "org = build('pair', TreeNode((('F', TreeNode()),)))\n"
        "Harness(org, DamConfig(robots=30, timeout=1.0), 0).run()\n"
        "print('numba' in sys.modules)\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True)  # fmt: skip
    assert out.stdout.split() == ["False"]


@pytest.mark.parametrize(("n", "modules"), [(2500, 0), (2500, 5), (3000, 400), (2100, 2000)])
def test_large_frame_is_the_same_on_one_thread_or_two(n: int, modules: int) -> None:
    """The large frame's chunks write only their own rows: with the world's worker thread
    taking chunks or without it, the readings are the same to the bit."""
    sensing.load_frame_kernels()
    poses, docked, normals, side = _swarm(n, modules, 7 * n + modules)
    one = sensing._frame_large(poses, 2.5, docked, (side, side), normals, sensing.ModuleGrid(),
                               threads=False)  # fmt: skip
    for _ in range(3):
        two = sensing._frame_large(poses, 2.5, docked, (side, side), normals,
                                   sensing.ModuleGrid(), threads=True)  # fmt: skip
        for a, b in zip(one, two, strict=True):
            assert np.array_equal(a.view(np.int64), b.view(np.int64))


def test_module_table_grows_as_modules_join_and_is_rebuilt_when_one_leaves() -> None:
    """Modules joining one by one only add to the candidate table; a module leaving builds
    it again: either way each frame equals the separate sensors to the bit, robots far
    from the organism (whose ring search is long) and near it, the table's overflow too."""
    sensing.load_frame_kernels()
    n, modules = 1500, 300
    poses, _, normals, side = _swarm(n, modules, 11)
    grid = sensing.ModuleGrid()
    sensing._TABLE_CAP, cap = 4, sensing._TABLE_CAP  # some cells overflow: ring search
    try:
        for count in (1, 2, 9, 10, 150, 300, 120):
            part = np.zeros(n, dtype=bool)
            part[:count] = True
            got = sensing.frame_readings(poses, 2.5, part, (side, side), normals, grid)
            want = _composed(poses, part, normals, side, side)
            for g, w in zip(got, want, strict=True):
                assert np.array_equal(g.view(np.int64), w.view(np.int64))
    finally:
        sensing._TABLE_CAP = cap


def test_a_large_run_is_the_same_with_the_frame_on_one_thread_or_two() -> None:
    """A DAM run above ``PAIRWISE_MAX`` robots (the compiled frame, its chunks shared with
    the world's worker thread or not) gives the same poses and events to the bit."""
    from shapec.compiler.ir import build
    from shapec.dsl.tree import TreeNode
    from shapec.formers.dam.config import DamConfig
    from shapec.formers.dam.harness import Harness

    org = build("line", TreeNode((("F", TreeNode((("M", TreeNode()),))),)))
    runs = []
    saved = sensing.FRAME_THREADS
    try:
        for threads in (False, True):
            sensing.FRAME_THREADS = threads
            h = Harness(org, DamConfig(robots=260, timeout=30.0), 3)
            result = h.run()
            runs.append((h.world.poses(), [(e.time, e.kind, e.robot) for e in h.events],
                         result.status))  # fmt: skip
    finally:
        sensing.FRAME_THREADS = saved
    (p1, e1, s1), (p2, e2, s2) = runs
    assert np.array_equal(p1.view(np.int64), p2.view(np.int64))
    assert e1 == e2 and s1 == s2
