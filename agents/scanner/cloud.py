"""Point-cloud utilities shared by the environment and the service."""

from __future__ import annotations

from collections.abc import Iterable

import numpy as np

from agents.scanner.errors import EmptyCloudError, ScannerError


def accumulate(clouds: Iterable[np.ndarray]) -> np.ndarray:
    """Stack point clouds (e.g. `Scan.points` of several acquisitions) into one.

    Args:
        clouds: arrays of shape (N_i, 3) [m].

    Returns:
        (sum N_i, 3) float array; (0, 3) when there is nothing to stack.
    """
    parts = [np.asarray(c, dtype=float).reshape(-1, 3) for c in clouds]
    return np.concatenate(parts) if parts else np.zeros((0, 3))


def voxel_downsample(points: np.ndarray, voxel_m: float) -> np.ndarray:
    """Replace the points in each occupied voxel by their centroid.

    Args:
        points: (N, 3) points [m].
        voxel_m: voxel edge length [m], > 0.

    Returns:
        (M, 3) centroids, M <= N, ordered by voxel index.
    """
    if not voxel_m > 0:
        raise ScannerError(f"voxel_m = {voxel_m!r} is out of range; allowed: > 0")
    points = np.asarray(points, dtype=float).reshape(-1, 3)
    if len(points) == 0:
        return points
    keys = np.floor(points / voxel_m).astype(np.int64)
    _, inverse, counts = np.unique(keys, axis=0, return_inverse=True, return_counts=True)
    inverse = inverse.reshape(-1)
    sums = np.zeros((len(counts), 3))
    np.add.at(sums, inverse, points)
    return sums / counts[:, None]


def fixed_size(
    points: np.ndarray,
    n: int,
    rng: np.random.Generator,
    voxel_m: float | None = 0.004,
) -> np.ndarray:
    """Exactly n points for a fixed-size observation: voxel downsample, then random choice.

    The voxel step evens out the density (near surfaces get many more rays than far ones); the
    seeded choice then takes n voxels without replacement, or all of them plus repeats drawn
    with replacement when fewer than n exist.

    Args:
        points: (N, 3) points [m], N >= 1.
        n: number of points wanted, >= 1.
        rng: random generator (seeded by the caller for determinism).
        voxel_m: voxel edge [m]; None to skip the voxel step.

    Returns:
        (n, 3) float array.

    Raises:
        EmptyCloudError: if `points` is empty (the caller handles the empty state).
    """
    if not isinstance(n, int | np.integer) or n < 1:
        raise ScannerError(f"n = {n!r} is out of range; allowed: integer >= 1")
    points = np.asarray(points, dtype=float).reshape(-1, 3)
    if len(points) == 0:
        raise EmptyCloudError("fixed_size needs at least one point, got an empty cloud")
    if voxel_m is not None:
        points = voxel_downsample(points, voxel_m)
    m = len(points)
    if m >= n:
        idx = rng.choice(m, size=n, replace=False)
    else:
        idx = np.concatenate([np.arange(m), rng.choice(m, size=n - m, replace=True)])
    return points[idx]
