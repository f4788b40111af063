"""A small shape prior of the session's motors, shared by the prior's tests (built once)."""

import pytest

from agents.cell import Cell
from agents.env.actions import ViewRanges
from agents.planning.shape_prior import PriorConfig, ShapePrior
from agents.planning.shape_prior.build import library_parts
from agents.scanner import CameraModel

PRIOR_CONFIG = PriorConfig(n_samples=256)  # small: the masks are rendered in the test


@pytest.fixture(scope="session")
def station():
    camera = CameraModel.load()
    return Cell.default(), camera, ViewRanges(r_m=(camera.min_distance_m, camera.max_distance_m))


@pytest.fixture(scope="session")
def meshes(motor_dir):
    return dict(library_parts([motor_dir], 2))


@pytest.fixture(scope="session")
def prior(meshes, station):
    """Two training parts of the session's motors, lying and standing, 256 samples."""
    return ShapePrior.build(list(meshes.items()), *station, PRIOR_CONFIG)
