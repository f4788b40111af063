"""Shared fixtures: the default cell and a starter-motor stand-in built from trimesh primitives."""

import numpy as np
import pytest
import trimesh

from agents.cell import Cell


def stand_in_motor() -> trimesh.Trimesh:
    """Housing 0.25 m long, 0.09 m diameter along x, a solenoid box on top; object frame [m]."""
    housing = trimesh.creation.cylinder(
        radius=0.045,
        height=0.25,
        transform=trimesh.transformations.rotation_matrix(np.pi / 2, [0, 1, 0]),
    )
    solenoid = trimesh.creation.box(
        extents=(0.12, 0.06, 0.06),
        transform=trimesh.transformations.translation_matrix([0, 0, 0.06]),
    )
    mesh = trimesh.util.concatenate([housing, solenoid])
    mesh.apply_translation([0.0, 0.0, -mesh.bounds[0][2]])
    return mesh


@pytest.fixture(scope="module")
def cell() -> Cell:
    return Cell.default()


@pytest.fixture(scope="module")
def motor_cell() -> Cell:
    c = Cell.default()
    c.set_object(mesh=stand_in_motor())
    return c
