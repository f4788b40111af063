"""Primitive builders shared by the parts, tuned for well-shaped triangles.

Embree slows down badly on long skinny triangles, so round solids are revolved from profiles
whose edges are resampled to about the arc length of one circle segment, and prisms get extra
divisions along their height. Circle segment counts scale with the diameter (24..64).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import manifold3d
import numpy as np

EDGE_MM = 4.5  # target edge length on large round surfaces [mm]
MIN_SEGMENTS = 24
MAX_SEGMENTS = 64
OVERLAP_MM = 1.0  # how far touching parts sink into each other so the union fuses

# (u, v, w) -> (x, y, z) = (w, u, v): a 2-D section in (u, v) = (y, z) extruded or revolved
# along w ends up with its axis along x (a proper rotation, a cyclic permutation).
_UVW_TO_YZX = np.array([[0.0, 0.0, 1.0, 0.0], [1.0, 0.0, 0.0, 0.0], [0.0, 1.0, 0.0, 0.0]])


def segments(diameter: float) -> int:
    """Circle segment count for a diameter [mm]: about ``EDGE_MM`` per edge, a multiple of 4."""
    n = 4 * round(math.pi * diameter / EDGE_MM / 4)
    return int(min(MAX_SEGMENTS, max(MIN_SEGMENTS, n)))


def _resample(points: np.ndarray, step: float) -> np.ndarray:
    """Insert points so that no edge of the closed polygon is longer than ``step``."""
    out = []
    for a, b in zip(points, np.roll(points, -1, axis=0), strict=True):
        n = max(1, math.ceil(np.linalg.norm(b - a) / step))
        out.extend(a + (b - a) * t for t in np.arange(n) / n)
    return np.asarray(out)


def _ccw(points: np.ndarray) -> np.ndarray:
    x, y = points[:, 0], points[:, 1]
    area = 0.5 * np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y)
    return points if area > 0 else points[::-1]


def polygon(points: Sequence[Sequence[float]]) -> manifold3d.CrossSection:
    """A cross-section from one simple polygon in either orientation [mm]."""
    return manifold3d.CrossSection([_ccw(np.asarray(points, dtype=float))])


def revolve_x(profile: Sequence[tuple[float, float]], max_radius: float) -> manifold3d.Manifold:
    """A solid of revolution about the x axis.

    Args:
        profile: Closed outline as (x, r) points [mm], r >= 0; edges on r = 0 lie on the axis.
        max_radius: Largest radius of the profile [mm]; sets the segment count.

    Returns:
        The solid, axis along x.
    """
    n = segments(2 * max_radius)
    step = max(1.0, 2 * math.pi * max_radius / n)
    pts = _resample(np.asarray([(r, x) for x, r in profile], dtype=float), step)
    return manifold3d.Manifold.revolve(polygon(pts), n).transform(_UVW_TO_YZX)


def prism_x(
    section: manifold3d.CrossSection, x0: float, length: float, edge: float
) -> manifold3d.Manifold:
    """Extrude a cross-section in the yz plane along +x.

    Args:
        section: Outline in (y, z) coordinates [mm].
        x0: Start of the prism on x [mm].
        length: Length along x [mm].
        edge: Target length of the side edges along x [mm].

    Returns:
        The prism from x0 to x0 + length.
    """
    solid = section.extrude(length, n_divisions=max(0, math.ceil(length / edge) - 1))
    return solid.transform(_UVW_TO_YZX).translate((x0, 0.0, 0.0))


def hexagon(across_corners_radius: float) -> manifold3d.CrossSection:
    """A regular hexagon with two corners on the first axis [mm]."""
    return manifold3d.CrossSection.circle(across_corners_radius, 6)


def circle(radius: float) -> manifold3d.CrossSection:
    """A circle with a diameter-dependent segment count [mm]."""
    return manifold3d.CrossSection.circle(radius, segments(2 * radius))
