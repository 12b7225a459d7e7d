"""Vectorised sensor models over robot poses: proximity, the recruiting beacon, walls, sides.

Pure numpy functions of poses (x, y, phi) so that a controller can be handed exactly what its
own sensors would see. Bearings are in the robot's frame: 0 straight ahead, positive to the
left (counter-clockwise), in [-pi, pi). Sides follow DESIGN.md: F = 0, R = 1, B = 2, L = 3
(clockwise), F along the heading.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

#: About 7 robot sizes (thesis 3.1.1): how far the recruiting beacon reaches.
BEACON_RANGE = 7.0
#: +-90 degrees around the docking side's outward normal: a half disc.
BEACON_HALF_ANGLE = math.pi / 2
#: Robots react to each other within 2.5 sizes, centre to centre.
REACTION_DISTANCE = 2.5


def wrap(angle: np.ndarray | float) -> np.ndarray:
    """Angles into [-pi, pi)."""
    return (np.asarray(angle, dtype=float) + math.pi) % (2.0 * math.pi) - math.pi


def bearing_to(poses: np.ndarray, points: np.ndarray) -> np.ndarray:
    """Bearing of points in each robot's frame; poses (..., 3), points broadcastable (..., 2)."""
    poses = np.asarray(poses, dtype=float)
    points = np.asarray(points, dtype=float)
    dx = points[..., 0] - poses[..., 0]
    dy = points[..., 1] - poses[..., 1]
    return wrap(np.arctan2(dy, dx) - poses[..., 2])


def to_robot_frame(pose: np.ndarray, points: np.ndarray) -> np.ndarray:
    """Points (..., 2) in the frame of one robot pose (x, y, phi): x ahead, y to the left.

    These are the thesis' Px', Py' (eq. 3.5) when the point is the goal."""
    x, y, phi = (float(v) for v in pose)
    d = np.asarray(points, dtype=float) - (x, y)
    c, s = math.cos(phi), math.sin(phi)
    return np.stack([d[..., 0] * c + d[..., 1] * s, -d[..., 0] * s + d[..., 1] * c], axis=-1)


def proximity(poses: np.ndarray, i: int | None, radius: float) -> tuple[np.ndarray, np.ndarray]:
    """Distances and bearings from robot i (or every robot, i = None) to all robots.

    Returns (N,) arrays for one robot, (N, N) for all (row = observer). Entries for the
    observer itself and for robots farther than radius are distance inf, bearing 0. For many
    robots prefer ``nearest`` (a k-d tree, no N x N arrays)."""
    poses = np.asarray(poses, dtype=float)
    obs = poses if i is None else poses[i : i + 1]
    dx = poses[None, :, 0] - obs[:, None, 0]
    dy = poses[None, :, 1] - obs[:, None, 1]
    dist = np.hypot(dx, dy)
    bearing = wrap(np.arctan2(dy, dx) - obs[:, None, 2])
    far = dist > radius
    if i is None:
        np.fill_diagonal(far, True)
    else:
        far[0, i] = True
    dist[far] = np.inf
    bearing[far] = 0.0
    return (dist, bearing) if i is None else (dist[0], bearing[0])


def nearest(
    poses: np.ndarray, radius: float, *, rows: np.ndarray | None = None
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """For each robot in rows (default all), the closest other robot within radius.

    Returns (index, distance, bearing), each (len(rows),): index -1, distance inf and bearing 0
    where no robot is in range. Ties go to the smaller index."""
    from scipy.spatial import cKDTree

    poses = np.asarray(poses, dtype=float)
    rows = np.arange(len(poses)) if rows is None else np.asarray(rows, dtype=np.intp)
    if len(poses) < 2 or len(rows) == 0:
        return (
            np.full(len(rows), -1, dtype=np.intp),
            np.full(len(rows), np.inf),
            np.zeros(len(rows)),
        )
    tree = cKDTree(poses[:, :2])
    dist, idx = tree.query(poses[rows, :2], k=2, distance_upper_bound=float(radius))
    # Column 0 is the robot itself (distance 0) unless another robot sits exactly on it.
    own = idx[:, 0] == rows
    d = np.where(own, dist[:, 1], dist[:, 0])
    j = np.where(own, idx[:, 1], idx[:, 0])
    found = np.isfinite(d)
    j = np.where(found, j, -1).astype(np.intp)
    safe = np.where(found, j, 0)
    b = np.where(found, bearing_to(poses[rows], poses[safe, :2]), 0.0)
    return j, d, b


def side_angle(phi: np.ndarray | float, side: np.ndarray | int) -> np.ndarray:
    """World angle of the outward normal of a robot's side (F = 0, R = 1, B = 2, L = 3)."""
    return wrap(np.asarray(phi, dtype=float) - np.asarray(side) * (math.pi / 2))


def side_point(pose: np.ndarray, side: int) -> np.ndarray:
    """Midpoint of a side of the unit square at pose (x, y, phi)."""
    a = float(side_angle(pose[2], side))
    return np.array([pose[0] + 0.5 * math.cos(a), pose[1] + 0.5 * math.sin(a)])


def docking_pose(pose: np.ndarray, side: int) -> np.ndarray:
    """Exact pose (x, y, phi) of a module docked with its front to this side of pose."""
    a = float(side_angle(pose[2], side))
    return np.array([pose[0] + math.cos(a), pose[1] + math.sin(a), float(wrap(a + math.pi))])


def approach_goal(pose: np.ndarray, side: int, gap: float = 1.0) -> np.ndarray:
    """Centre of the approach goal: ``gap`` robot sizes in front of the docking cell, i.e. the
    docked position pushed out along the side's normal (thesis: one robot size in front)."""
    a = float(side_angle(pose[2], side))
    r = 1.0 + gap
    return np.array([pose[0] + r * math.cos(a), pose[1] + r * math.sin(a)])


def in_beacon_sector(
    robot_xy: np.ndarray,
    beacon_xy: np.ndarray,
    beacon_normal_angle: float,
    range_: float = BEACON_RANGE,
    half_angle: float = BEACON_HALF_ANGLE,
) -> np.ndarray:
    """Which robots (rows of robot_xy, (k, 2) or (2,)) receive a beacon at beacon_xy that
    emits within half_angle of the direction beacon_normal_angle, up to range_ away.

    With the default +-90 degrees this is the thesis' half disc in front of the docking side
    (Fig. 3.10); pass the docking side's midpoint (``side_point``) as the beacon."""
    robot_xy = np.asarray(robot_xy, dtype=float)
    d = robot_xy - np.asarray(beacon_xy, dtype=float)
    dist = np.hypot(d[..., 0], d[..., 1])
    along = d[..., 0] * math.cos(beacon_normal_angle) + d[..., 1] * math.sin(beacon_normal_angle)
    # Angle test without arctan: cos(angle to the normal) >= cos(half_angle).
    within = along >= dist * math.cos(half_angle) - 1e-12
    return (dist <= range_) & within


def wall_distance(poses: np.ndarray, width: float, height: float) -> tuple[np.ndarray, np.ndarray]:
    """Distance from each robot's centre to the nearest arena wall and that wall's bearing
    (the direction of the closest wall point) in the robot's frame; each (N,)."""
    poses = np.asarray(poses, dtype=float)
    x, y = poses[:, 0], poses[:, 1]
    east, north = width - x, height - y
    gx, gy = np.minimum(x, east), np.minimum(y, north)
    use_x = gx <= gy
    towards = np.where(
        use_x,
        np.where(east <= x, 0.0, math.pi),
        np.where(north <= y, math.pi / 2, -math.pi / 2),
    )
    return np.where(use_x, gx, gy), wrap(towards - poses[:, 2])


def obstacle_distance(
    poses: np.ndarray, polygons: Sequence[np.ndarray]
) -> tuple[np.ndarray, np.ndarray]:
    """Distance from each robot's centre to the nearest obstacle outline and its bearing in
    the robot's frame; inf and 0 where there are no obstacles. Centres inside a polygon get
    distance 0."""
    poses = np.asarray(poses, dtype=float)
    n = len(poses)
    if not polygons:
        return np.full(n, np.inf), np.zeros(n)
    a = np.concatenate([np.asarray(p, dtype=float) for p in polygons])
    b = np.concatenate([np.roll(np.asarray(p, dtype=float), -1, axis=0) for p in polygons])
    p = poses[:, None, :2]
    ab = b - a
    t = np.clip(np.sum((p - a) * ab, axis=2) / np.maximum(np.sum(ab * ab, axis=1), 1e-12), 0, 1)
    closest = a + t[..., None] * ab
    d = np.hypot(*(closest - p).transpose(2, 0, 1))
    k = np.argmin(d, axis=1)
    rows = np.arange(n)
    dist = d[rows, k]
    inside = np.zeros(n, dtype=bool)
    for poly in polygons:
        inside |= points_in_polygon(poses[:, :2], np.asarray(poly, dtype=float))
    return np.where(inside, 0.0, dist), bearing_to(poses, closest[rows, k])


def points_in_polygon(points: np.ndarray, poly: np.ndarray) -> np.ndarray:
    """Even-odd rule: which points (k, 2) lie strictly inside the polygon (m, 2)."""
    x, y = points[:, 0:1], points[:, 1:2]
    x0, y0 = poly[:, 0], poly[:, 1]
    x1, y1 = np.roll(x0, -1), np.roll(y0, -1)
    crosses = (y0 > y) != (y1 > y)
    with np.errstate(divide="ignore", invalid="ignore"):
        xi = x0 + (y - y0) * (x1 - x0) / (y1 - y0)
    return np.sum(crosses & (x < xi), axis=1) % 2 == 1
