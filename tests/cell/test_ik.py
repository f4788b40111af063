"""Closed-form UR inverse kinematics against pinocchio forward kinematics."""

import numpy as np
import pytest

from agents.cell import ik_closed_form
from agents.cell.ik import expand_periodic, nearest_first


def _wrap(a):
    return (a + np.pi) % (2 * np.pi) - np.pi


def test_ik_of_fk_recovers_q_for_1000_random_configurations(cell):
    rng = np.random.default_rng(0)
    for q in rng.uniform(-np.pi, np.pi, (1000, 6)):
        T = cell.fk_flange(q)
        sols = ik_closed_form(T)
        assert np.min(np.abs(_wrap(sols - q)).max(axis=1)) < 1e-6
        for s in sols:
            assert np.linalg.norm(cell.fk_flange(s)[:3, 3] - T[:3, 3]) < 1e-6
            np.testing.assert_allclose(cell.fk_flange(s)[:3, :3], T[:3, :3], atol=1e-6)


def test_ik_returns_all_eight_solutions_for_a_generic_pose(cell):
    T = cell.fk_flange(np.array([0.3, -1.0, 1.0, -0.5, 1.2, -2.0]))
    sols = ik_closed_form(T)
    assert sols.shape == (8, 6)
    assert len({tuple(np.round(s, 6)) for s in sols}) == 8


def test_ik_handles_the_wrist_singularity(cell):
    q = np.array([0.2, -1.2, 1.4, -0.7, 0.0, 0.5])  # theta5 = 0: wrist 1 and 3 axes aligned
    T = cell.fk_flange(q)
    sols = ik_closed_form(T)
    assert len(sols) > 0
    for s in sols:
        np.testing.assert_allclose(cell.fk_flange(s), T, atol=1e-6)


def test_cell_ik_lists_every_2pi_equivalent_inside_the_limits(cell):
    q = np.array([0.3, -1.0, 1.0, -0.5, 1.2, -2.0])
    T = cell.fk(q)
    sols = np.array(cell.ik(T))
    # 8 branches x 2 equivalents for each of the five +-360 deg joints (elbow +-180 deg).
    assert sols.shape == (8 * 32, 6)
    assert np.all(sols >= cell.lower) and np.all(sols <= cell.upper)
    assert len({tuple(np.round(s, 6)) for s in sols}) == len(sols)
    for s in sols[::17]:
        np.testing.assert_allclose(cell.fk(s), T, atol=1e-6)


def test_out_of_reach_pose_gives_no_solution():
    T = np.eye(4)
    T[:3, 3] = [2.0, 0.0, 0.5]
    assert ik_closed_form(T).shape == (0, 6)


def test_nearest_first_stays_in_limits_and_near_the_reference():
    lower, upper = np.full(6, -2 * np.pi), np.full(6, 2 * np.pi)
    upper[2], lower[2] = np.pi, -np.pi
    q = np.array([[3.0, -3.0, 0.5, -0.1, 0.1, 2.0]])
    ref = np.array([5.5, -5.5, 0.0, 6.0, -6.0, 0.0])
    (near,) = nearest_first([tuple(q[0])], ref, lower, upper)
    np.testing.assert_allclose(near, [3.0, -3.0, 0.5, -0.1 + 2 * np.pi, 0.1 - 2 * np.pi, 2.0])
    # An equivalent past the limit is not offered: the joint stays at its own value.
    assert nearest_first([tuple(q[0])], np.full(6, 6.2), lower, upper)[0][4] == pytest.approx(0.1)
    assert expand_periodic(q, lower, upper).shape == (32, 6)
    # A row with a joint that has no equivalent inside the bounds is dropped; nearest first.
    lower[0], upper[0] = 1.0, 2.0
    rows = [(1.5, 0, 0, 0, 0, 0.3), (1.5, 0, 0, 0, 0, 0.1), (2.5, 0, 0, 0, 0, 0)]
    near = nearest_first(rows, np.full(6, 0.0), lower, upper)
    assert [r[5] for r in near] == pytest.approx([0.1, 0.3])


@pytest.mark.parametrize("shape", [(3, 3), (4,)])
def test_cell_ik_rejects_a_malformed_pose(cell, shape):
    with pytest.raises(ValueError, match="4x4"):
        cell.ik(np.zeros(shape))
