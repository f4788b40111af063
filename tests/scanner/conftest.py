"""Shared scenes for the scanner tests: primitives with analytic answers, metres."""

import numpy as np
import pytest
import trimesh

from agents.scanner import CameraModel, look_at


@pytest.fixture(scope="session")
def camera() -> CameraModel:
    return CameraModel.load()


@pytest.fixture(scope="session")
def coaxial_camera(camera: CameraModel) -> CameraModel:
    """The default camera with the projector at the camera centre (no projector shadow)."""
    return camera.replace(T_camera_projector=np.eye(4))


@pytest.fixture(scope="session")
def sphere() -> trimesh.Trimesh:
    return trimesh.creation.icosphere(subdivisions=5, radius=0.05)


def _top_down(height_m: float) -> np.ndarray:
    return look_at(np.array([0.0, 0.0, height_m]), np.zeros(3), up=(0.0, 1.0, 0.0))


@pytest.fixture(scope="session")
def top_down():
    """Camera pose above the origin at a height [m], looking down -z, image x along object +x."""
    return _top_down
