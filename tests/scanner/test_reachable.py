import numpy as np
import pytest
import trimesh

from agents.scanner import Coverage, ScannerError
from agents.scanner.clamp import ClampConfig, clamp_occluder
from agents.scanner.reachable import SectorGrid, best_reachable_coverage


@pytest.fixture(scope="module")
def clamped_box():
    box = trimesh.creation.box(extents=(0.2, 0.1, 0.1))
    box.apply_translation((0.0, 0.0, 0.05))
    return box, clamp_occluder(box)


def test_the_clamp_grips_the_bottom_sides_and_sits_under_the_part(clamped_box):
    box, clamp = clamped_box
    assert clamp.bounds[1, 2] == pytest.approx(0.35 * 0.1)  # jaws 35 % of the height
    assert clamp.bounds[0, 2] == pytest.approx(-0.01)  # plate under z = 0
    assert clamp.bounds[0, 1] < box.bounds[0, 1] and clamp.bounds[1, 1] > box.bounds[1, 1]
    with pytest.raises(ScannerError, match="jaw_height_fraction"):
        ClampConfig(jaw_height_fraction=0.0)


def test_unseeable_surface_stays_in_the_denominator(clamped_box, camera):
    # The bottom face (1/5 of the box area) rests on the plate and the jaws hide the lower 35 %
    # of the two long sides over 40 % of their length: 0.35 * 0.4 * 2 * 0.02 m^2 of 0.1 m^2.
    box, clamp = clamped_box
    cov = Coverage(box, 20000, seed=0, occluders=clamp, camera=camera)
    T0 = np.eye(4)
    T0[2, 3] = 0.01
    views = SectorGrid(r_m=(0.6,), table_steps=8).views(T0, np.array([0.0, 0.0, 0.06]))
    result = best_reachable_coverage(cov, views, greedy_steps=5)
    hidden = 0.02 + 0.35 * 0.4 * 2 * 0.02
    assert result.percent == pytest.approx(100.0 * (1.0 - hidden / 0.1), abs=1.5)
    assert result.n_views == len(views)
    assert np.all(np.diff(result.greedy_percent) >= 0.0)
    assert result.greedy_percent[-1] <= result.percent
    assert cov.percent == 0.0
