"""Collision classification: self, station, object from a mesh or from a point cloud."""

import numpy as np
import pytest
import trimesh

from agents.cell import Cell, CellInputError, T_turntable_view, stand_in_motor

STATION = {"table", "turntable", "plate", "jaw", "object"}


def test_known_free_configurations_are_valid(cell):
    assert cell.is_valid(cell.q_home, 0.0)
    assert cell.is_valid(np.zeros(6), 0.0)  # arm stretched out along -x, above the table
    assert cell.is_valid(np.deg2rad([0, -90, 0, -90, 0, 0]), 0.0)  # upright


def test_upper_arm_pushed_into_the_table_collides_with_the_table(cell):
    q = np.deg2rad([0, 60, 0, 0, 0, 0])
    assert not cell.is_valid(q, 0.0)
    assert ("upper_arm", "table") in cell.colliding_pairs(q, 0.0)


def test_folded_elbow_is_a_self_collision(cell):
    q = np.deg2rad([0, -90, 170, 0, 0, 0])
    pairs = cell.colliding_pairs(q, 0.0)
    assert not cell.is_valid(q, 0.0)
    assert pairs and all(not (set(p) & STATION) for p in pairs)


def test_configuration_outside_the_joint_limits_is_invalid(cell):
    q = cell.q_home.copy()
    q[2] = np.deg2rad(185)
    assert not cell.is_valid(q, 0.0)


def _camera_into_object(cell: Cell) -> list[np.ndarray]:
    """IK solutions that put the optical centre inside the object's top, looking down."""
    T = np.eye(4)
    T[:3, :3] = np.diag([1.0, -1.0, -1.0])
    T[:3, 3] = (cell.T_base_object(0.0) @ np.array([0.0, 0.0, 0.10, 1.0]))[:3]
    return cell.ik(T)


def test_mesh_object_blocks_a_camera_driven_through_it():
    c = Cell.default()
    sols = _camera_into_object(c)
    free_without = [q for q in sols if c.is_valid(q, 0.0)]
    assert free_without
    c.set_object(mesh=stand_in_motor())
    assert not any(c.is_valid(q, 0.0) for q in free_without)
    assert any(("camera", "object") in c.colliding_pairs(q, 0.0) for q in free_without)


def test_object_from_points_blocks_a_camera_driven_through_it():
    c = Cell.default()
    sols = [q for q in _camera_into_object(c) if c.is_valid(q, 0.0)]
    points = stand_in_motor().sample(2000, seed=0)
    c.set_object(points=points[points[:, 2] > 0.04])  # only the upper half was seen
    assert not any(c.is_valid(q, 0.0) for q in sols)
    assert c.object_body.is_hull and c.object_body.bounds[0, 2] == pytest.approx(0.0)


def test_object_rotates_with_the_table(motor_cell):
    # A camera 5 cm beside the object's +x end, looking down: free once the table turns 90 deg.
    T = np.eye(4)
    T[:3, :3] = np.diag([1.0, -1.0, -1.0])
    T[:3, 3] = (motor_cell.T_base_object(0.0) @ np.array([0.11, 0.0, 0.35, 1.0]))[:3]
    r0 = motor_cell.reach(T, 0.0, motor_cell.q_home)
    r90 = motor_cell.reach(T, 90.0, motor_cell.q_home)
    assert r0.ok and r90.ok
    moved = T.copy()
    moved[2, 3] -= 0.25  # optical centre 0.1 m above the seat, right above the housing end
    assert motor_cell.reach(moved, 0.0, motor_cell.q_home).reason == "collision"
    assert motor_cell.reach(moved, 90.0, motor_cell.q_home).ok


def test_fixture_mesh_is_in_the_object_frame_and_rotates_with_the_table(motor_cell):
    fixture = motor_cell.fixture_mesh_object()
    # Turntable top face at the seat height below the object frame origin (z = 0 at the seat).
    seat = motor_cell.config.layout.plate_size[2]
    assert fixture.bounds[1][2] == pytest.approx(0.045)  # jaw tops
    assert fixture.bounds[0][2] == pytest.approx(-seat - motor_cell.config.layout.turntable_height)
    jaws_y = motor_cell.object_body.bounds[:, 1]
    inner = fixture.vertices[np.abs(fixture.vertices[:, 1]) < 0.06]
    assert np.isclose(np.abs(inner[:, 1]), jaws_y[1], atol=1e-9).any()
    for deg in (0.0, 37.0):
        in_base = fixture.copy().apply_transform(motor_cell.T_base_object(deg))
        jaw_centre_obj = np.array([0.0, jaws_y[1] + 0.0125, 0.02, 1.0])
        expect = motor_cell.T_base_object(deg) @ jaw_centre_obj
        assert in_base.contains([expect[:3]])[0]


def test_jaws_close_on_the_object_width():
    c = Cell.default()
    wide = trimesh.creation.box(extents=(0.2, 0.2, 0.1))
    wide.apply_translation([0, 0, 0.05])
    c.set_object(mesh=wide)
    v = c.fixture_mesh_object().vertices
    ys = v[v[:, 2] > 1e-6, 1]  # above the seat: the jaws only
    assert ys.max() == pytest.approx(0.1 + c.config.layout.jaw_size[1])


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"points": np.zeros((3, 3))}, "N >= 4"),
        ({"mesh": trimesh.creation.box(extents=(100, 100, 100))}, "millimetres"),
    ],
)
def test_set_object_rejects_bad_input(kwargs, match):
    with pytest.raises(CellInputError, match=match):
        Cell.default().set_object(**kwargs)


def test_the_broad_phase_check_agrees_with_asking_every_pair(motor_cell, pairwise_collides):
    """Near-contact configurations (reachable views, joints nudged) and random ones: the
    checker's two-stage broad-phase answer equals asking each pair at its margin."""
    rng = np.random.default_rng(3)
    free = [motor_cell.q_home]
    for deg in (0.0, 90.0, 200.0):
        for phi, theta in ((60.0, 40.0), (100.0, 30.0), (120.0, 60.0)):
            T = motor_cell.T_base_turntable @ T_turntable_view(phi, theta, 0.45)
            res = motor_cell.reach(T, deg, motor_cell.q_home)
            if res.ok:
                free.append(res.q)
    checker, answers = motor_cell._checker, []
    for i in range(600):
        q = free[i % len(free)] + rng.normal(0.0, 0.25, 6) if i < 450 else rng.uniform(-3, 3, 6)
        angle = float(rng.uniform(0.0, 2 * np.pi))
        got = checker.collides(q, angle)
        assert got == pairwise_collides(motor_cell, q, angle), (q, angle)
        answers.append(got)
    assert 0.1 < np.mean(answers) < 0.9  # both answers occur


def test_collision_data_carry_each_pairs_margin_and_activity(motor_cell):
    """The data's margins and active pairs are set from matrices in two calls: each pair must
    get its own margin (plus the extra) and activity, in pinocchio's pair order."""
    from agents.cell.collision import _geometry_data

    cm = motor_cell._collision
    pairs = [(p.first, p.second) for p in cm.geom_model.collisionPairs]
    assert [tuple(p) for p in cm.pairs.tolist()] == pairs
    assert cm.exact_of  # a mesh object: its exact pairs come after its box pairs
    gd = _geometry_data(cm, lambda k: k % 3 != 1, 0.02)
    margins = [req.security_margin for req in gd.collisionRequests]
    assert margins == pytest.approx([m + 0.02 for m in cm.margins], abs=1e-12)
    assert list(gd.activeCollisionPairs) == [k % 3 != 1 for k in range(len(pairs))]
    groups = [(cm.groups[i], cm.groups[j]) for i, j in pairs]
    object_margin = motor_cell.config.collision.environment_margin
    for (first, second), margin in zip(groups, cm.margins, strict=True):
        if "object" in (first, second) or "object_exact" in (first, second):
            assert margin == pytest.approx(object_margin)
