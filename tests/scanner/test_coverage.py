import numpy as np
import pytest
import trimesh

from agents.scanner import Coverage, RayScene, ScannerError, look_at, sector_views

N = 20000
# Binomial sampling error of a fraction near 0.5 with N samples is ~0.35 percentage points.
TOL_PCT = 1.5


def sphere_cap_percent(distance_m: float, radius_m: float, limit_deg: float) -> float:
    """Area fraction [%] of a sphere whose normal is within `limit_deg` of the direction to a
    point at `distance_m` from the centre (the camera and projector at the same point).

    At polar angle a the cosine of incidence is (D cos a - R) / sqrt(D^2 + R^2 - 2 D R cos a);
    it falls with a, so the visible set is the cap a <= a*, of area fraction (1 - cos a*) / 2.
    """
    D, R, c_lim = distance_m, radius_m, np.cos(np.radians(limit_deg))

    def cos_incidence(a: float) -> float:
        return (D * np.cos(a) - R) / np.sqrt(D * D + R * R - 2 * D * R * np.cos(a))

    lo, hi = 0.0, np.pi / 2
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if cos_incidence(mid) >= c_lim else (lo, mid)
    return 100.0 * (1.0 - np.cos(lo)) / 2.0


@pytest.mark.parametrize("limit_deg", [89.0, 60.0])
def test_a_sphere_seen_from_far_covers_the_spherical_cap(
    top_down, sphere, coaxial_camera, limit_deg
):
    camera = coaxial_camera.replace(incidence_limit_deg=limit_deg)
    cov = Coverage(sphere, N, seed=1, camera=camera)
    cov.update(top_down(1.0))
    assert cov.percent == pytest.approx(sphere_cap_percent(1.0, 0.05, limit_deg), abs=TOL_PCT)


def test_a_cube_seen_face_on_covers_one_sixth(top_down, camera):
    cube = trimesh.creation.box(extents=(0.1, 0.1, 0.1))
    cov = Coverage(cube, N, seed=2, camera=camera)
    cov.update(top_down(0.6))
    assert cov.percent == pytest.approx(100.0 / 6.0, abs=TOL_PCT)
    assert np.all(cov.points[cov.covered, 2] > 0.0499)


def test_a_part_hidden_behind_a_wall_gets_nothing(top_down, sphere, camera):
    wall = trimesh.creation.box(extents=(0.6, 0.6, 0.01))
    wall.apply_translation((0.0, 0.0, 0.3))
    cov = Coverage(sphere, N, seed=3, occluders=wall, camera=camera)
    assert cov.update(top_down(0.6)) == 0.0
    assert cov.percent == 0.0


def test_a_projector_shadow_removes_surface_the_camera_alone_sees(top_down, camera, coaxial_camera):
    # A 0.3 m plate (0.01 m thick) under the camera; a small box halfway up blocks only the
    # projector's rays (the projector is 0.112 m along +x): its shadow on the plate is
    # x in [0.068, 0.148], y in [-0.04, 0.04], 0.0064 m^2 of the plate's 0.192 m^2.
    plate = trimesh.creation.box(extents=(0.3, 0.3, 0.01))
    plate.apply_translation((0.0, 0.0, -0.005))
    blocker = trimesh.creation.box(extents=(0.04, 0.04, 0.02))
    blocker.apply_translation((0.11, 0.0, 0.31))
    T = top_down(0.6)
    shadowed = Coverage(plate, N, seed=4, occluders=blocker, camera=camera)
    shadowed.update(T)
    lit = Coverage(plate, N, seed=4, occluders=blocker, camera=coaxial_camera)
    lit.update(T)
    assert lit.percent == pytest.approx(100 * 0.09 / 0.192, abs=TOL_PCT)
    assert shadowed.percent == pytest.approx(100 * (0.09 - 0.0064) / 0.192, abs=TOL_PCT)
    p = shadowed.points
    in_shadow = (p[:, 0] > 0.07) & (p[:, 0] < 0.146) & (np.abs(p[:, 1]) < 0.038) & (p[:, 2] > -1e-6)
    assert in_shadow.sum() > 100
    assert not shadowed.covered[in_shadow].any()
    assert lit.covered[in_shadow].all()


@pytest.mark.parametrize("distance_m", [0.3, 1.3])
def test_surface_outside_the_working_distance_is_dropped(top_down, sphere, camera, distance_m):
    cov = Coverage(sphere, 2000, seed=5, camera=camera)
    assert cov.update(top_down(distance_m)) == 0.0


@pytest.mark.parametrize(("tilt_deg", "covered"), [(70.0, True), (80.0, False)])
def test_grazing_surface_is_dropped_beyond_the_incidence_limit(coaxial_camera, tilt_deg, covered):
    tile = trimesh.creation.box(extents=(0.04, 0.04, 0.002))
    tile.apply_translation((0.0, 0.0, -0.001))
    a = np.radians(tilt_deg)
    eye = 0.6 * np.array([np.sin(a), 0.0, np.cos(a)])
    cov = Coverage(tile, 4000, seed=6, camera=coaxial_camera)
    cov.update(look_at(eye, np.zeros(3)))
    top = cov.points[:, 2] > -1e-6
    assert cov.covered[top].all() == covered
    assert cov.covered[top].any() == covered


def test_same_seed_gives_the_same_samples_and_coverage(sphere, camera):
    views = sector_views([60, 120], [30, 60], [0.6], [0, 180], np.eye(4), [0, 0, 0])
    runs = []
    for seed in (7, 7, 8):
        cov = Coverage(sphere, 5000, seed=seed, camera=camera)
        runs.append((cov.points.copy(), [cov.update(v.T_object_camera) for v in views]))
    np.testing.assert_array_equal(runs[0][0], runs[1][0])
    assert runs[0][1] == runs[1][1]
    assert not np.array_equal(runs[0][0], runs[2][0])


def test_coverage_never_decreases_never_exceeds_100_and_sums_its_increments(sphere, camera):
    views = sector_views(
        np.linspace(0, 330, 12), [10, 45, 80, 100, 135, 170], [0.6], [0], np.eye(4), [0, 0, 0]
    )
    cov = Coverage(sphere, 5000, seed=9, camera=camera)
    union = np.zeros(cov.n_samples, dtype=bool)
    history, total = [0.0], 0.0
    for view in views:
        union |= cov.visible_mask(view.T_object_camera)
        total += cov.update(view.T_object_camera)
        history.append(cov.percent)
    assert np.all(np.diff(history) >= 0.0)
    assert cov.percent <= 100.0
    assert cov.percent > 95.0
    assert total == pytest.approx(cov.percent)
    np.testing.assert_array_equal(cov.covered, union)


def test_visible_mask_and_copy_leave_the_original_untouched_and_reset_clears(
    top_down, sphere, camera
):
    cov = Coverage(sphere, 3000, seed=10, camera=camera)
    T = top_down(0.6)
    mask = cov.visible_mask(T)
    assert mask.any() and cov.percent == 0.0
    twin = cov.copy()
    twin.update(T)
    assert cov.percent == 0.0
    assert twin.percent == pytest.approx(100.0 * mask.mean())
    assert twin.scene is cov.scene
    twin.reset()
    assert twin.percent == 0.0 and not twin.covered.any()


def test_a_nonpositive_sample_count_or_a_foreign_scene_is_rejected(sphere):
    with pytest.raises(ScannerError, match="n_samples"):
        Coverage(sphere, 0)
    other = RayScene(trimesh.creation.box(extents=(0.1, 0.1, 0.1)))
    with pytest.raises(ScannerError, match="object faces"):
        Coverage(sphere, 100, scene=other)
