import numpy as np
import pytest

from agents.scanner import CameraConfigError, CameraModel
from agents.scanner.camera import ASSET_DIR

# Pinhole fields of view from the reference table (zivid-isaac-sim camera models).
EXPECTED_FOV_DEG = {
    "zivid2plus_m60": (52.5, 44.9),
    "zivid2_m70": (57.1, 37.2),
    "zivid2plus_m130": (33.8, 28.5),
}

EXPECTED_FOCUS_M = {"zivid2plus_m60": 0.6, "zivid2_m70": 0.7, "zivid2plus_m130": 1.3}


@pytest.mark.parametrize("name", sorted(EXPECTED_FOV_DEG))
def test_every_shipped_camera_loads_with_the_published_field_of_view(name):
    camera = CameraModel.load(name)
    assert camera.name == name
    np.testing.assert_allclose(camera.fov_deg, EXPECTED_FOV_DEG[name], atol=0.06)
    assert 0.105 < np.linalg.norm(camera.p_camera_projector) < 0.115
    assert camera.focus_distance_m == EXPECTED_FOCUS_M[name]


def test_every_yaml_in_the_asset_folder_is_a_tested_model():
    assert sorted(p.stem for p in ASSET_DIR.glob("*.yaml")) == sorted(EXPECTED_FOV_DEG)


def test_binning_divides_the_grid_and_the_central_ray_looks_along_z():
    camera = CameraModel.load().replace(binning=8)
    assert camera.grid_shape == (2048 // 8, 2448 // 8)
    rays = camera.pixel_rays
    assert rays.shape == (256, 306, 3)
    np.testing.assert_allclose(np.linalg.norm(rays, axis=-1), 1.0)
    centre = rays[128, 153]
    assert centre[2] > 0.9999


def test_corner_rays_pass_through_the_corner_binned_pixel_centres():
    camera = CameraModel.load().replace(binning=4)
    corner = camera.pixel_rays[0, 0]
    centre_px = (4 - 1) / 2  # the first binned pixel spans sensor pixels 0..3
    assert -corner[0] / corner[2] == pytest.approx((camera.cx_px - centre_px) / camera.fx_px)
    assert -corner[1] / corner[2] == pytest.approx((camera.cy_px - centre_px) / camera.fy_px)
    assert 2 * np.degrees(np.arctan(-corner[0] / corner[2])) == pytest.approx(52.5, abs=0.2)


@pytest.mark.parametrize(
    ("changes", "key"),
    [
        ({"binning": 0}, "binning"),
        ({"incidence_limit_deg": 95.0}, "incidence_limit_deg"),
        ({"min_distance_m": 1.5}, "working_distance_m"),
        ({"depth_noise_sigma_m": -1.0}, "depth_noise_sigma_m"),
        ({"focus_distance_m": 3.0}, "focus_distance_m"),
    ],
)
def test_out_of_range_parameters_raise_an_error_naming_the_key(changes, key):
    with pytest.raises(CameraConfigError, match=key):
        CameraModel.load().replace(**changes)


def test_unknown_model_and_incomplete_file_raise_clear_errors(tmp_path):
    with pytest.raises(CameraConfigError, match="known models"):
        CameraModel.load("no_such_camera")
    path = tmp_path / "half.yaml"
    path.write_text("resolution_px: [10, 10]\n")
    with pytest.raises(CameraConfigError, match="lacks keys"):
        CameraModel.from_yaml(path)
