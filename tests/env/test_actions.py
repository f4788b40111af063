import numpy as np
import pytest

from agents.env.actions import MAPPERS, View, ViewRanges

RANGES = ViewRanges(r_m=(0.35, 1.1))


def test_action_corners_map_onto_the_published_ranges():
    lo = MAPPERS["3t1r"].to_view(-np.ones(4), RANGES)
    hi = MAPPERS["3t1r"].to_view(np.ones(4), RANGES)
    assert (lo.phi_deg, lo.theta_deg, lo.r_m, lo.turntable_deg) == (45.0, 22.5, 0.35, 0.0)
    assert (hi.phi_deg, hi.theta_deg, hi.r_m, hi.turntable_deg) == (135.5, 67.5, 1.1, 360.0)


def test_3t3r_corrections_span_plus_minus_ten_degrees_and_3t1r_has_none():
    view = MAPPERS["3t3r"].to_view(np.array([0, 0, 0, 1, -1, 0]), RANGES)
    assert (view.alpha_deg, view.beta_deg) == (10.0, -10.0)
    assert MAPPERS["3t1r"].to_view(np.zeros(4), RANGES).alpha_deg == 0.0


def test_to_action_inverts_to_view_for_both_variants():
    rng = np.random.default_rng(3)
    for mapper in MAPPERS.values():
        a = rng.uniform(-1, 1, mapper.dim).astype(np.float32)
        back = mapper.to_action(mapper.to_view(a, RANGES), RANGES)
        np.testing.assert_allclose(back, a, atol=1e-6)


def test_actions_outside_the_box_are_clipped_and_wrong_lengths_rejected():
    view = MAPPERS["3t1r"].to_view(np.array([5.0, -5.0, 0.0, 0.0]), RANGES)
    assert view.phi_deg == 135.5 and view.theta_deg == 22.5
    with pytest.raises(ValueError, match="3t1r action needs 4 values"):
        MAPPERS["3t1r"].to_view(np.zeros(6), RANGES)


def test_camera_looks_at_the_target_from_the_spherical_position_with_image_rows_level():
    target = np.array([0.0, 0.0, 0.1])
    T = View(90.0, 45.0, 0.6, 0.0).T_turntable_camera(target)
    expected = target + 0.6 * np.array([0.0, np.sin(np.pi / 4), np.cos(np.pi / 4)])
    np.testing.assert_allclose(T[:3, 3], expected, atol=1e-12)
    z_c = T[:3, 2]
    np.testing.assert_allclose(z_c, (target - expected) / 0.6, atol=1e-12)
    assert abs(T[2, 0]) < 1e-12  # image x axis horizontal: roll gamma = 0
    assert T[2, 1] < 0  # image y points down
    np.testing.assert_allclose(T[:3, :3].T @ T[:3, :3], np.eye(3), atol=1e-12)


def test_3t3r_tilt_correction_turns_the_optical_axis_by_alpha():
    target = np.zeros(3)
    T0 = View(90.0, 45.0, 0.6, 0.0).T_turntable_camera(target)
    T1 = View(90.0, 45.0, 0.6, 0.0, alpha_deg=7.0).T_turntable_camera(target)
    angle = np.degrees(np.arccos(np.clip(T0[:3, 2] @ T1[:3, 2], -1, 1)))
    assert angle == pytest.approx(7.0, abs=1e-9)
    np.testing.assert_allclose(T0[:3, 3], T1[:3, 3])


def test_ranges_reject_an_inverted_interval():
    with pytest.raises(ValueError, match="r_m"):
        ViewRanges(r_m=(1.0, 0.5))
