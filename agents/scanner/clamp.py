"""A clamp-like occluder for coverage studies: a base plate and two jaws gripping the part.

A stand-in for the cell's real fixture: it blocks rays and hides the surface it touches, which
is what bounds the reachable coverage. Built as boxes around the part's bounding box.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import trimesh

from agents.scanner.errors import ScannerError


@dataclasses.dataclass(frozen=True)
class ClampConfig:
    """Sizes of the clamp-like occluder.

    Attributes:
        plate_margin_m: how far the base plate extends beyond the part on each side [m].
        plate_thickness_m: base plate thickness [m].
        jaw_height_fraction: jaw height as a fraction of the part's height (0..1).
        jaw_thickness_m: jaw thickness along y [m].
        jaw_length_fraction: jaw length along x as a fraction of the part's length (0..1).
        jaw_squeeze_m: how far each jaw reaches into the part's bounding box [m] (so it touches).
    """

    plate_margin_m: float = 0.03
    plate_thickness_m: float = 0.01
    jaw_height_fraction: float = 0.35
    jaw_thickness_m: float = 0.02
    jaw_length_fraction: float = 0.4
    jaw_squeeze_m: float = 0.004

    def __post_init__(self) -> None:
        for name in ("jaw_height_fraction", "jaw_length_fraction"):
            value = getattr(self, name)
            if not 0.0 < value <= 1.0:
                raise ScannerError(f"{name} = {value!r} is out of range; allowed: 0 < value <= 1")


def clamp_occluder(mesh: trimesh.Trimesh, config: ClampConfig = ClampConfig()) -> trimesh.Trimesh:
    """Boxes gripping the bottom sides of `mesh` (object frame, z up, z = 0 at its lowest point).

    Args:
        mesh: the part [m].
        config: sizes.

    Returns:
        The occluder mesh in the object frame [m]: a plate whose top is z = 0 and two jaws
        pressed against the part's +-y sides from the plate up.
    """
    lo, hi = np.asarray(mesh.bounds, dtype=float)
    size = hi - lo
    c = config
    plate = _box(
        (lo[0] - c.plate_margin_m, lo[1] - c.plate_margin_m, lo[2] - c.plate_thickness_m),
        (hi[0] + c.plate_margin_m, hi[1] + c.plate_margin_m, lo[2]),
    )
    x_half = 0.5 * c.jaw_length_fraction * size[0]
    x_mid = 0.5 * (lo[0] + hi[0])
    z_top = lo[2] + c.jaw_height_fraction * size[2]
    jaws = [
        _box(
            (x_mid - x_half, lo[1] - c.jaw_thickness_m, lo[2]),
            (x_mid + x_half, lo[1] + c.jaw_squeeze_m, z_top),
        ),
        _box(
            (x_mid - x_half, hi[1] - c.jaw_squeeze_m, lo[2]),
            (x_mid + x_half, hi[1] + c.jaw_thickness_m, z_top),
        ),
    ]
    return trimesh.util.concatenate([plate, *jaws])


def _box(lo: tuple[float, float, float], hi: tuple[float, float, float]) -> trimesh.Trimesh:
    lo_a, hi_a = np.asarray(lo), np.asarray(hi)
    return trimesh.creation.box(
        extents=hi_a - lo_a, transform=trimesh.transformations.translation_matrix((lo_a + hi_a) / 2)
    )
