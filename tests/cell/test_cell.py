"""The Cell facade: reach selection, pickling, input checks."""

import pickle

import numpy as np
import pytest

from agents.cell import Cell, CellInputError, T_turntable_view


def test_reach_picks_the_collision_free_solution_nearest_to_the_current_configuration(motor_cell):
    T = motor_cell.T_base_turntable @ T_turntable_view(80.0, 40.0, 0.6)
    q_ref = motor_cell.q_home
    res = motor_cell.reach(T, 20.0, q_ref)
    assert res.ok and res.n_solutions == 8
    np.testing.assert_allclose(motor_cell.fk(res.q), T, atol=1e-9)
    free = [q for q in motor_cell.ik(T) if motor_cell.is_valid(q, 20.0)]
    best = min(np.abs(q - q_ref).sum() for q in free)
    assert np.abs(res.q - q_ref).sum() == pytest.approx(best)


def test_pickling_round_trip_gives_the_same_results(motor_cell):
    clone = pickle.loads(pickle.dumps(motor_cell))
    rng = np.random.default_rng(3)
    for q in rng.uniform(-np.pi, np.pi, (200, 6)):
        assert clone.is_valid(q, 15.0) == motor_cell.is_valid(q, 15.0)
    T = motor_cell.T_base_turntable @ T_turntable_view(100.0, 50.0, 0.5)
    np.testing.assert_array_equal(
        clone.reach(T, 5.0, clone.q_home).q, motor_cell.reach(T, 5.0, motor_cell.q_home).q
    )
    np.testing.assert_allclose(
        clone.fixture_mesh_object().bounds, motor_cell.fixture_mesh_object().bounds
    )


def test_point_cloud_body_survives_pickling():
    c = Cell.default()
    points = np.random.default_rng(0).uniform(-0.05, 0.05, (100, 3)) + np.array([0, 0, 0.06])
    c.set_object(points=points)
    clone = pickle.loads(pickle.dumps(c))
    assert clone.object_body.is_hull and clone.object_body.margin_m == c.object_body.margin_m


@pytest.mark.parametrize("q", [np.zeros(5), np.full(6, np.nan)])
def test_bad_joint_vectors_are_rejected_with_a_message(cell, q):
    with pytest.raises(CellInputError, match="6 finite joint angles"):
        cell.is_valid(q, 0.0)


def test_giving_mesh_and_points_together_is_an_error(cell):
    with pytest.raises(CellInputError, match="not both"):
        cell.set_object(mesh=object(), points=np.zeros((4, 3)))


def test_a_body_clamped_again_reuses_its_geometry_and_pickles_without_it(motor_cell):
    body = motor_cell.object_body
    geometry = body.geometry
    motor_cell.set_body(None)
    motor_cell.set_body(body)
    assert body.geometry is geometry  # built once per body, not per clamping
    clone = pickle.loads(pickle.dumps(body))
    assert "geometry" not in clone.__dict__
    np.testing.assert_array_equal(clone.vertices, body.vertices)
    rng = np.random.default_rng(5)
    other = Cell.default()
    other.set_body(clone)
    for q in rng.uniform(-np.pi, np.pi, (100, 6)):
        assert other.is_valid(q, 0.0) == motor_cell.is_valid(q, 0.0)
