"""The trajectory metrics (scripts/trajectory.py) against cases worked by hand,
by the TUM RGB-D benchmark's definitions (evaluate_ate.py, evaluate_rpe.py)."""
import sys

import numpy as np
import pytest

from conftest import ROOT

sys.path.insert(0, str(ROOT / "scripts"))
from trajectory import (absolute_trajectory_error, read_tum, relative_pose_error,  # noqa: E402
                        write_tum)


def translation(x, y, z):
    T = np.eye(4)
    T[:3, 3] = [x, y, z]
    return T


def rigid(yaw, t):
    T = np.eye(4)
    c, s = np.cos(yaw), np.sin(yaw)
    T[:2, :2] = [[c, -s], [s, c]]
    T[:3, 3] = t
    return T


E = 0.01  # m
# Four poses 1 s apart along x; the estimate is off in z by +E, -E, -E, +E: no
# rotation or shift of the whole can take that out (no mean, no slope along x).
TRUTH = {float(k): translation(k, 0.0, 0.0) for k in range(4)}
OFFSETS = [E, -E, -E, E]


def estimate(frame=np.eye(4)):
    """The estimate, seen from another frame (what Horn's alignment removes)."""
    return {s: frame @ translation(s, 0.0, dz) for s, dz in zip(sorted(TRUTH), OFFSETS)}


def test_ate_is_the_rms_of_what_alignment_cannot_remove():
    ate, n = absolute_trajectory_error(estimate(), TRUTH)
    assert n == 4
    assert ate == pytest.approx(E, abs=1e-9)
    # The same estimate in a frame turned 30 deg and moved: the same ATE.
    ate, _ = absolute_trajectory_error(estimate(rigid(np.radians(30), [2.0, -1.0, 0.5])), TRUTH)
    assert ate == pytest.approx(E, abs=1e-9)


def test_rpe_over_one_second_compares_each_pose_with_the_next():
    # Steps 0-1, 1-2, 2-3 are off in z by -2E, 0, +2E: RMSE 2E sqrt(2/3).
    rpe, n = relative_pose_error(estimate(), TRUTH, delta=1.0)
    assert n == 3
    assert rpe == pytest.approx(2 * E * np.sqrt(2.0 / 3.0), abs=1e-9)
    # Over 2 s: steps 0-2 and 1-3, off by -2E and +2E.
    rpe, n = relative_pose_error(estimate(), TRUTH, delta=2.0)
    assert n == 2
    assert rpe == pytest.approx(2 * E, abs=1e-9)


def test_stamps_are_associated_within_the_limit_and_files_round_trip(tmp_path):
    late = {s + 0.01: T for s, T in estimate(rigid(np.pi, [0.0, 0.0, 1.0])).items()}
    assert absolute_trajectory_error(late, TRUTH)[0] == pytest.approx(E, abs=1e-6)
    too_late = {s + 0.05: T for s, T in late.items()}
    assert absolute_trajectory_error(too_late, TRUTH)[1] == 0
    path = tmp_path / "estimate.tum"
    write_tum(path, late)  # a half turn about z among them: the quaternion's other branch
    back = read_tum(path)
    assert sorted(back) == pytest.approx(sorted(late))
    for s in late:
        assert np.abs(back[min(back, key=lambda b: abs(b - s))] - late[s]).max() < 1e-5
