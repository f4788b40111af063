import numpy as np
import pytest
import trimesh

from agents.scanner import RayScene, acquire, visible


def test_noise_free_points_lie_on_the_sphere_with_outward_unit_normals(top_down, sphere, camera):
    scan = acquire(sphere, top_down(0.6), camera)
    assert len(scan.points) > 1000
    radii = np.linalg.norm(scan.points, axis=1)
    np.testing.assert_allclose(radii, 0.05, atol=2e-4)  # faceted icosphere: chord sag <= 0.2 mm
    np.testing.assert_allclose(np.linalg.norm(scan.normals, axis=1), 1.0)
    assert np.all(np.einsum("ij,ij->i", scan.normals, scan.points) > 0)
    np.testing.assert_array_equal(scan.normals, sphere.face_normals[scan.face_ids])
    assert np.all(scan.points[:, 2] > 0)


def test_every_acquired_point_passes_the_shared_visibility_rules(top_down, sphere, camera):
    scene = RayScene(sphere)
    T = top_down(0.6)
    scan = acquire(scene, T, camera)
    assert visible(scene, camera, T, scan.points, scan.normals).all()


def test_the_number_of_points_follows_the_binned_pixel_footprint(top_down, camera):
    # A 0.1 m square seen face-on at 0.6 m spans 0.1 * f / 0.6 px on the full sensor.
    tile = trimesh.creation.box(extents=(0.1, 0.1, 0.002))
    tile.apply_translation((0.0, 0.0, -0.001))
    for binning in (4, 8):
        cam = camera.replace(binning=binning)
        side_px = 0.1 * cam.fx_px / 0.6 / binning
        n = len(acquire(tile, top_down(0.6), cam).points)
        assert n == pytest.approx(side_px**2, rel=0.03)


def test_hits_behind_a_wall_or_on_it_are_never_returned(top_down, sphere, camera):
    wall = trimesh.creation.box(extents=(0.6, 0.6, 0.01))
    wall.apply_translation((0.0, 0.0, 0.3))
    scan = acquire(RayScene(sphere, wall), top_down(0.6), camera)
    assert len(scan.points) == 0 and scan.points.shape == (0, 3)


def test_a_projector_shadow_removes_points_the_camera_alone_sees(top_down, camera, coaxial_camera):
    plate = trimesh.creation.box(extents=(0.3, 0.3, 0.01))
    plate.apply_translation((0.0, 0.0, -0.005))
    blocker = trimesh.creation.box(extents=(0.04, 0.04, 0.02))
    blocker.apply_translation((0.11, 0.0, 0.31))
    scene = RayScene(plate, blocker)

    def in_shadow(points):
        return (points[:, 0] > 0.07) & (points[:, 0] < 0.146) & (np.abs(points[:, 1]) < 0.038)

    assert in_shadow(acquire(scene, top_down(0.6), coaxial_camera).points).sum() > 100
    assert in_shadow(acquire(scene, top_down(0.6), camera).points).sum() == 0


def test_out_of_range_surfaces_yield_no_points(top_down, sphere, camera):
    assert len(acquire(sphere, top_down(1.3), camera).points) == 0
    assert len(acquire(sphere, top_down(0.3), camera).points) == 0


def test_depth_noise_moves_points_along_the_rays_with_the_configured_sigma(top_down, camera):
    tile = trimesh.creation.box(extents=(0.1, 0.1, 0.002))
    tile.apply_translation((0.0, 0.0, -0.001))
    cam = camera.replace(depth_noise_sigma_m=0.001)
    T = top_down(0.6)
    clean = acquire(tile, T, cam)
    noisy = acquire(tile, T, cam, rng=np.random.default_rng(0))
    again = acquire(tile, T, cam, rng=np.random.default_rng(0))
    np.testing.assert_array_equal(noisy.points, again.points)
    along = noisy.points - clean.points
    rays = clean.points - T[:3, 3]
    rays /= np.linalg.norm(rays, axis=1, keepdims=True)
    cross = np.linalg.norm(np.cross(along, rays), axis=1)
    assert cross.max() < 1e-9
    assert np.std(np.einsum("ij,ij->i", along, rays)) == pytest.approx(0.001, rel=0.05)
