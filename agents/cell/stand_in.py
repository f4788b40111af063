"""A starter-motor stand-in built from trimesh primitives (bench, tests, pictures)."""

from __future__ import annotations

import numpy as np
import trimesh


def stand_in_motor() -> trimesh.Trimesh:
    """Housing 0.25 m long, 0.09 m diameter along x, a 0.12 x 0.06 x 0.06 m solenoid box on
    top; object frame [m] (x = 0 at the centre of the x extent, z = 0 at the lowest point)."""
    turn = trimesh.transformations.rotation_matrix(np.pi / 2, [0, 1, 0])
    housing = trimesh.creation.cylinder(radius=0.045, height=0.25, transform=turn)
    solenoid = trimesh.creation.box(
        extents=(0.12, 0.06, 0.06),
        transform=trimesh.transformations.translation_matrix([0, 0, 0.06]),
    )
    mesh = trimesh.util.concatenate([housing, solenoid])
    mesh.apply_translation([0.0, 0.0, -mesh.bounds[0][2]])
    return mesh
