"""Compiled kernels (numba) for the DAM controllers' common states and the per-tick metrics.

``flock_and_recover`` is Flocking and Recover (``shapec.formers.dam.flocking``) as one loop over
the robots in those states: each row from its own sensor row and random column, with the same
float operations in the same order as the numpy expressions it replaces (no fast-math: no
reassociation, no fused multiply-adds; the angle wrap is Python's float modulo, which numpy's
``remainder`` matches to the bit), so a run is the same bit for bit. numba is imported and the
kernels compiled (cached on disk, next to this module) at their first use.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from shapec.formers.dam.fsm import DOCKING, FLOCKING, LOCATE_BEACON, RECOVER

_compiled: dict[str, Any] = {}
A = np.ndarray  # the kernels' array arguments
# Module constants: numba freezes them into the compiled code (as flocking's HALF_PI and
# lattice.wrap_array's pi and 2 pi).
_PI = np.pi
_HALF_PI = np.pi / 2
_TWO_PI = 2.0 * np.pi

#: The order of ``flock_and_recover``'s ``params`` (``flock_params`` builds them).
PARAMS = (
    "change_below", "flock_turn", "grace_distance", "reaction_distance", "wall_reaction",
    "recover_min", "recover_max", "recover_grace", "wall_follow", "flock_speed",
    "recover_speed", "max_turn", "recover_backoff", "align_speed", "follow_near",
    "wall_follow_distance", "wall_follow_gain", "wall_follow_gain_d",
)  # fmt: skip


def load() -> None:
    """Compile (or load from the disk cache) every kernel here now: a run of a large swarm
    pays numba's start-up in its setup, not in its first tick."""
    f, b = np.zeros(2), np.zeros(2, dtype=bool)
    state = np.full(2, -1, dtype=np.int8)  # robots in no state: the kernels write nothing
    col = np.zeros((2, 2, 3))[:, 0, :]  # a strided column of the streams' block, as a tick's
    # numba loads a kernel's code at its first call for the argument types: call each once
    # with the types a run passes.
    _kernel("flock")(0.0, col, state, f, f, f, b, f, f, f, f, f, f, f, f, f, f, b, f, f, f,
                     np.zeros(len(PARAMS)))  # fmt: skip
    two_b, two_f = np.zeros((2, 2), dtype=bool), np.zeros((2, 2))
    _kernel("count_states")(state, two_b, np.zeros((2, 2), dtype=np.int64))
    _kernel("count_distance")(f, f.copy(), two_b, two_f)
    _kernel("state_counts")(np.zeros(2, dtype=np.int8), 9)


def flock_params(cfg: Any) -> np.ndarray:
    """The model parameters ``flock_and_recover`` reads, as one float64 array (``PARAMS``);
    derived ones computed as the numpy code computes them."""
    derived = {
        "change_below": cfg.control_period / cfg.flock_turn_change,
        "follow_near": 2.0 * cfg.wall_follow_distance,
    }
    return np.array([derived[p] if p in derived else float(getattr(cfg, p)) for p in PARAMS])


def flock_and_recover(
    t: float,
    col: np.ndarray,
    state: np.ndarray,
    ctrl: tuple[np.ndarray, ...],
    sensors: tuple[np.ndarray, ...],
    v: np.ndarray,
    w: np.ndarray,
    params: np.ndarray,
) -> None:
    """One tick of Flocking and Recover for every robot in them, in place.

    ``ctrl``: the controller's (turn, recover_dir, recover_t0, by_wall, follow_until,
    follow_side, grace_until, reverse_until); ``sensors``: the frame's (near_dist,
    near_bearing, wall_dist, wall_bearing, module_dist, module_bearing, bumped,
    bump_bearing); ``col``: the tick's (N, 3) uniforms; ``params``: ``flock_params``."""
    _kernel("flock")(t, col, state, *ctrl, *sensors, v, w, params)


def _compile_flock() -> Any:
    import numba

    @numba.njit(cache=True, nogil=True)
    def flock(
        t: float, col: A, state: A, turn: A, recover_dir: A, recover_t0: A, by_wall: A,
        follow_until: A, follow_side: A, grace_until: A, reverse_until: A, near_dist: A,
        near_bearing: A, wall_dist: A, wall_bearing: A, module_dist: A, module_bearing: A,
        bumped: A, bump_bearing: A, v: A, w: A, p: A,
    ) -> None:  # fmt: skip
        change_below, flock_turn, grace_distance, reaction_distance = p[0], p[1], p[2], p[3]
        wall_reaction, recover_min, recover_max, recover_grace = p[4], p[5], p[6], p[7]
        wall_follow, flock_speed, recover_speed, max_turn = p[8], p[9], p[10], p[11]
        recover_backoff, align_speed, follow_near = p[12], p[13], p[14]
        follow_distance, gain, gain_d = p[15], p[16], p[17]
        for i in range(state.shape[0]):
            s = state[i]
            flock = s == FLOCKING
            rec = s == RECOVER
            if not (flock or rec):
                continue
            if flock and col[i, 0] < change_below:
                turn[i] = (2.0 * col[i, 1] - 1.0) * flock_turn
            reach = grace_distance if t < grace_until[i] else reaction_distance
            robot_ahead = near_dist[i] < reach and abs(near_bearing[i]) < _HALF_PI
            module_closer = module_dist[i] < wall_dist[i]
            surface_d = module_dist[i] if module_closer else wall_dist[i]
            surface_b = module_bearing[i] if module_closer else wall_bearing[i]
            surface_ahead = surface_d < wall_reaction and abs(surface_b) < _HALF_PI
            threat = robot_ahead or surface_ahead
            if flock and (threat or bumped[i]):
                if robot_ahead:
                    b = near_bearing[i]
                elif surface_ahead:
                    b = surface_b
                else:
                    b = bump_bearing[i]
                recover_dir[i] = -1.0 if b >= 0 else 1.0
                recover_t0[i] = t
                by_wall[i] = surface_ahead and not module_closer and not robot_ahead
                follow_until[i] = -1.0
                state[i] = RECOVER
                flock = False
                rec = True
            if rec:
                turned = t - max(recover_t0[i], reverse_until[i])
                done = (turned >= recover_min and not threat) or t - recover_t0[i] >= recover_max
                if done:
                    # Out of Recover this tick: neither state's commands (the numpy masks').
                    state[i] = FLOCKING
                    grace_until[i] = t + recover_grace
                    if wall_follow > 0 and by_wall[i]:
                        follow_until[i] = t + col[i, 2] * wall_follow
                        follow_side[i] = 1.0 if wall_bearing[i] >= 0 else -1.0
                    continue
            if flock:
                v[i] = flock_speed
                w[i] = turn[i]
                if wall_follow > 0 and t < follow_until[i] and wall_dist[i] < follow_near:
                    side = follow_side[i]
                    error = (wall_bearing[i] - side * _HALF_PI + _PI) % _TWO_PI - _PI
                    turn_rate = gain * error
                    turn_rate = turn_rate + side * gain_d * (wall_dist[i] - follow_distance)
                    w[i] = min(max(turn_rate, -max_turn), max_turn)
            else:
                v[i] = recover_speed
                w[i] = recover_dir[i] * max_turn * 0.8
                if bumped[i] and abs(bump_bearing[i]) < _HALF_PI and t >= reverse_until[i]:
                    reverse_until[i] = t + recover_backoff
                if t < reverse_until[i]:
                    v[i] = -0.5 * align_speed
                    w[i] = 0.0

    return flock


def count_states(state: np.ndarray, in_state: np.ndarray, ticks: np.ndarray) -> None:
    """``Metrics.count_states`` for a large swarm: ``in_state`` (2, N) whether each robot is
    Flocking (row 0) or recruiting (row 1: LocateBeacon, Alignment, Docking), added to the
    ``ticks`` (2, N) of each."""
    _kernel("count_states")(state, in_state, ticks)


def count_distance(
    dist: np.ndarray, last: np.ndarray, in_state: np.ndarray, out: np.ndarray
) -> None:
    """``Metrics.count_distance`` for a large swarm: each robot's path length since ``last``
    (updated to ``dist``) added to ``out`` (2, N) as ``inc * in_state``, the numpy products."""
    _kernel("count_distance")(dist, last, in_state, out)


def state_counts(state: np.ndarray, states: int) -> np.ndarray:
    """``np.bincount(state, minlength=states)`` for states in [0, states)."""
    return _kernel("state_counts")(state, states)


def _kernel(name: str) -> Any:
    kernel = _compiled.get(name)
    if kernel is None:
        _compiled.update(_compile_counts() if name != "flock" else {"flock": _compile_flock()})
        kernel = _compiled[name]
    return kernel


def _compile_counts() -> dict[str, Any]:
    import numba

    @numba.njit(cache=True, nogil=True)
    def count_states(state: np.ndarray, in_state: np.ndarray, ticks: np.ndarray) -> None:
        for i in range(state.shape[0]):
            s = state[i]
            flock = s == FLOCKING
            recruiting = s >= LOCATE_BEACON and s <= DOCKING
            in_state[0, i] = flock
            in_state[1, i] = recruiting
            ticks[0, i] += flock
            ticks[1, i] += recruiting

    @numba.njit(cache=True, nogil=True)
    def count_distance(
        dist: np.ndarray, last: np.ndarray, in_state: np.ndarray, out: np.ndarray
    ) -> None:
        for i in range(dist.shape[0]):
            inc = dist[i] - last[i]
            last[i] = dist[i]
            out[0, i] += inc * (1.0 if in_state[0, i] else 0.0)
            out[1, i] += inc * (1.0 if in_state[1, i] else 0.0)

    @numba.njit(cache=True, nogil=True)
    def state_counts(state: np.ndarray, states: int) -> np.ndarray:
        counts = np.zeros(states, dtype=np.int64)
        for i in range(state.shape[0]):
            counts[state[i]] += 1
        return counts

    return {"count_states": count_states, "count_distance": count_distance,
            "state_counts": state_counts}  # fmt: skip
