import numpy as np
import pytest

from agents.scanner import (
    EmptyCloudError,
    ScannerError,
    VoxelGrid,
    accumulate,
    fixed_size,
    voxel_downsample,
)


def test_accumulate_stacks_clouds_and_handles_none():
    a, b = np.zeros((3, 3)), np.ones((2, 3))
    assert accumulate([a, b]).shape == (5, 3)
    assert accumulate([]).shape == (0, 3)


def test_voxel_downsample_replaces_each_voxel_by_its_centroid():
    points = np.array([[0.001, 0.001, 0.001], [0.003, 0.003, 0.003], [0.011, 0.0, 0.0]])
    out = voxel_downsample(points, 0.01)
    assert len(out) == 2
    np.testing.assert_allclose(sorted(out[:, 0]), [0.002, 0.011])
    with pytest.raises(ScannerError, match="voxel_m"):
        voxel_downsample(points, 0.0)


@pytest.mark.parametrize("n_points", [5, 512, 20000])
def test_fixed_size_returns_exactly_n_points_from_the_cloud(n_points):
    points = np.random.default_rng(0).uniform(-0.1, 0.1, (n_points, 3))
    out = fixed_size(points, 512, np.random.default_rng(1), voxel_m=None)
    assert out.shape == (512, 3)
    assert np.isin(out.view([("", float)] * 3), points.view([("", float)] * 3)).all()
    if n_points >= 512:
        assert len(np.unique(out, axis=0)) == 512


def test_fixed_size_is_deterministic_for_a_seed():
    points = np.random.default_rng(0).uniform(-0.1, 0.1, (5000, 3))
    a = fixed_size(points, 256, np.random.default_rng(3))
    b = fixed_size(points, 256, np.random.default_rng(3))
    c = fixed_size(points, 256, np.random.default_rng(4))
    np.testing.assert_array_equal(a, b)
    assert not np.array_equal(a, c)


def test_fixed_size_evens_out_density_with_the_voxel_step():
    rng = np.random.default_rng(0)
    dense = rng.uniform(0.0, 0.01, (10000, 3))  # one 1 cm cube, very dense
    sparse = rng.uniform(0.0, 0.1, (1000, 3)) + np.array([0.2, 0.0, 0.0])  # a 10 cm cube, sparse
    out = fixed_size(np.concatenate([dense, sparse]), 256, rng, voxel_m=0.005)
    assert np.mean(out[:, 0] < 0.1) < 0.05


def test_fixed_size_of_an_empty_cloud_raises_a_clear_error():
    with pytest.raises(EmptyCloudError, match="empty"):
        fixed_size(np.zeros((0, 3)), 16, np.random.default_rng(0))


def test_voxel_grid_fed_scan_by_scan_equals_voxelising_the_union():
    rng = np.random.default_rng(0)
    scans = [rng.uniform(-0.05, 0.05, (n, 3)) + 0.01 * i for i, n in enumerate((3000, 0, 1, 2500))]
    grid = VoxelGrid(0.004)
    for scan in scans:
        grid.add(scan)
    union = voxel_downsample(np.concatenate(scans), 0.004)
    assert len(grid) == len(union)
    np.testing.assert_allclose(grid.centroids(), union, atol=1e-12)
    # every centroid stays inside its own voxel, so the points of one voxel were pooled
    keys = np.floor(np.concatenate(scans) / 0.004)
    assert len(np.unique(keys, axis=0)) == len(union)


def test_voxel_grid_rejects_points_it_cannot_index():
    with pytest.raises(ScannerError, match="finite"):
        VoxelGrid(0.004).add(np.array([[np.nan, 0.0, 0.0]]))
    with pytest.raises(ScannerError, match="within"):
        VoxelGrid(0.004).add(np.array([[1e5, 0.0, 0.0]]))
