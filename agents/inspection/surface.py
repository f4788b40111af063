"""Dents and scrapes on the round surfaces: the cloud against a cylinder fitted to it.

A dent (1-3 mm deep) or a gouge (0.5-1.5 mm) is smaller than the differences between the
family's members, so no reference can show it; but the yoke and the solenoid can are cylinders,
and the cloud itself says which: a cylinder is fitted to the points on such a surface (axis
near the motor's, robust to the pits themselves by trimming), and the points that lie inside it
by more than ``min_depth_m`` are the candidate pits, in connected clusters. Their depth and size
are the evidence ``dent`` and ``gouge`` are fitted on.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components
from scipy.spatial import cKDTree

__all__ = ["Pit", "clusters", "fit_cylinder", "pits"]


def clusters(points: np.ndarray, radius_m: float) -> tuple[int, np.ndarray]:
    """(how many, which of each point): the connected clusters of points closer than
    ``radius_m`` (single linkage)."""
    pairs = cKDTree(points).query_pairs(radius_m, output_type="ndarray")
    n = len(points)
    graph = coo_matrix((np.ones(len(pairs)), (pairs[:, 0], pairs[:, 1])), shape=(n, n))
    return connected_components(graph, directed=False)


class Pit(NamedTuple):
    """The deepest cluster of points inside the fitted cylinder: its depth (median of its
    points' depths [m]), its points, its centre (the points' frame) and the fit's spread."""

    depth_m: float
    points: int
    centre: tuple[float, float, float]
    spread_m: float


def fit_cylinder(points: np.ndarray, iterations: int = 3) -> tuple[np.ndarray, np.ndarray]:
    """A cylinder with its axis near +x fitted to ``points`` (Gauss-Newton on the radial
    distance, the worst 10 % dropped after each pass).

    Returns:
        (params, residuals): params (cy, cz, ty, tz, R) with the axis through (0, cy, cz) along
        (1, ty, tz); residuals (n,) the signed radial distance of every point [m] (negative:
        inside).
    """
    x, y, z = points[:, 0], points[:, 1], points[:, 2]
    cy, cz = float(np.mean(y)), float(np.mean(z))
    p = np.array([cy, cz, 0.0, 0.0, float(np.mean(np.hypot(y - cy, z - cz)))])
    use = np.ones(len(points), dtype=bool)
    for _ in range(iterations):
        for _ in range(8):
            dy, dz = y - p[0] - p[2] * x, z - p[1] - p[3] * x
            rho = np.maximum(np.hypot(dy, dz), 1e-9)
            r = rho - p[4]
            J = np.stack([-dy / rho, -dz / rho, -x * dy / rho, -x * dz / rho,
                          -np.ones_like(rho)], axis=1)  # fmt: skip
            step, *_ = np.linalg.lstsq(J[use], -r[use], rcond=None)
            p += step
            if np.abs(step).max() < 1e-7:
                break
        dy, dz = y - p[0] - p[2] * x, z - p[1] - p[3] * x
        r = np.hypot(dy, dz) - p[4]
        use = np.abs(r) <= np.quantile(np.abs(r), 0.9)
    return p, r


def pits(points: np.ndarray, min_depth_m: float = 0.0006, cluster_m: float = 0.006) -> Pit:
    """The deepest pit of a round surface's points (axis near +x, see ``fit_cylinder``); a
    zero pit when there are too few points to fit or nothing lies inside."""
    if len(points) < 30:
        return Pit(0.0, 0, (0.0, 0.0, 0.0), 0.0)
    _, r = fit_cylinder(points)
    spread = float(np.median(np.abs(r)))
    inside = np.flatnonzero(r < -min_depth_m)
    if len(inside) < 2:
        return Pit(0.0, len(inside), (0.0, 0.0, 0.0), spread)
    pts = points[inside]
    n, which = clusters(pts, cluster_m)
    best = max(range(n), key=lambda k: -r[inside][which == k].sum())
    members = which == best
    depth = float(-np.median(r[inside][members]))
    centre = tuple(float(v) for v in pts[members].mean(0))
    return Pit(depth, int(members.sum()), centre, spread)
