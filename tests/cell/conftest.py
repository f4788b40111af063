"""Shared fixtures: the default cell, empty and with the starter-motor stand-in."""

import numpy as np
import pytest

from agents.cell import Cell, stand_in_motor


@pytest.fixture(scope="module")
def cell() -> Cell:
    return Cell.default()


@pytest.fixture(scope="module")
def motor_cell() -> Cell:
    c = Cell.default()
    c.set_object(mesh=stand_in_motor())
    return c


def load_mesh_recheck():
    """tests/cell/mesh_recheck.py as a module (pytest's importlib mode puts no test folder on
    sys.path; bench/cell_recheck.py loads it the same way)."""
    import importlib.util
    import sys
    from pathlib import Path

    path = Path(__file__).with_name("mesh_recheck.py")
    spec = importlib.util.spec_from_file_location("mesh_recheck", path)
    module = importlib.util.module_from_spec(spec)
    sys.modules.setdefault("mesh_recheck", module)
    spec.loader.exec_module(module)
    return module


@pytest.fixture(scope="session")
def recheck():
    """The independent mesh re-check module."""
    return load_mesh_recheck()


def _pairwise_collides(cell: Cell, q: np.ndarray, angle_rad: float, less_m: float = 0.0) -> bool:
    """The reference answer: every listed pair asked on its own (no broad phase), the object
    by its exact mesh, each pair at its own margin minus ``less_m`` [m]."""
    import pinocchio as pin

    cm = cell._collision
    gd = pin.GeometryData(cm.geom_model)
    boxes = set(cm.exact_of)
    for k, req in enumerate(gd.collisionRequests):
        req.security_margin = cm.margins[k] - less_m
    q7 = np.append(q, angle_rad)
    model = cell._kin.model
    pin.updateGeometryPlacements(model, model.createData(), cm.geom_model, gd, q7)
    return any(
        pin.computeCollision(cm.geom_model, gd, k) for k in range(len(cm.margins)) if k not in boxes
    )


@pytest.fixture(scope="session")
def pairwise_collides():
    """``(cell, q, angle_rad, less_m=0) -> bool``: the pair-by-pair reference check."""
    return _pairwise_collides
