"""A recruit's beacon fixes fused with its odometry (shapec.formers.dam.beacon_fix)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from shapec.compiler.load import compile_file
from shapec.formers.dam.beacon_fix import BeaconFix
from shapec.formers.dam.config import DamConfig
from shapec.formers.dam.faults import FaultSpec
from shapec.formers.dam.harness import Harness

EXAMPLES = Path(__file__).resolve().parent.parent / "examples"


def test_exact_fixes_give_the_odometry_pose_bit_for_bit() -> None:
    fix = BeaconFix.for_period(0.1, 1.0)
    for k in range(20):
        pose = (3.0 + 0.17 * k, 4.0 - 0.03 * k, 0.1 * k)
        assert fix.update(pose, pose) == pose


def test_the_first_fix_is_taken_alone_and_later_ones_are_averaged() -> None:
    fix = BeaconFix.for_period(0.1, 1.0)  # weight 0.1
    assert fix.update((0.0, 0.0, 0.0), (1.0, 0.0, 0.5)) == (1.0, 0.0, 0.5)
    x, y, phi = fix.update((2.0, 0.0, 0.5), (2.0, 0.0, 0.5))  # moved 2, this fix says exact
    assert math.isclose(x, 2.9) and y == 0.0 and phi == 0.5
    assert BeaconFix.for_period(0.1, 0.0).update((0.0, 0.0, 0.0), (1.0, 2.0, 0.0)) == (1, 2, 0)


def test_noisy_beacon_fixes_are_smoothed_against_the_odometry() -> None:
    # The fault injector's IR receiver (6 degrees of bearing noise: about 0.7 sizes sideways
    # at 7 sizes from the beacon); a recruit driving straight at the beacon at 1.5 sizes/s.
    org = compile_file(EXAMPLES / "cross.org")
    h = Harness(org, DamConfig(), 3, faults=FaultSpec(range_noise=0.1, bearing_noise_deg=6))
    poses = h.world.poses()
    bumped, locked = np.zeros(h.n, dtype=bool), h.links.locked
    beacon = (22.5, 22.5)
    fix = BeaconFix.for_period(0.1, 1.0)
    raw_err, est_err = [], []
    for k in range(40):
        pose = (beacon[0] + 7.0 - 0.15 * k, beacon[1], math.pi)
        poses[5] = pose
        got = h.sensors.frame(poses, bumped, locked).beacon_pose(5, beacon)
        est = fix.update(pose, got)
        if k >= 10:  # after a second of fixes
            raw_err.append(math.hypot(got[0] - pose[0], got[1] - pose[1]))
            est_err.append(math.hypot(est[0] - pose[0], est[1] - pose[1]))
    assert np.sqrt(np.mean(np.square(est_err))) < 0.4 * np.sqrt(np.mean(np.square(raw_err)))
