"""The prior's sight: what a hypothesis shows from any camera pose is, on the candidates, what
its rendered masks say; off the candidates, what rendering the turned part from that pose shows;
the coverage estimate reads it for off-grid scans (rays evidence) and keeps the cloud-only
evidence for a prior without meshes (format 2, still loadable)."""

import json

import numpy as np
import pytest

from agents.env.actions import T_object_camera, View
from agents.env.observation import p_object_centre
from agents.env.placement import Placement
from agents.inspection.calibration import Calibration
from agents.inspection.coverage import CoverageEstimator
from agents.planning.shape_prior import Hypothesis, ShapePrior
from agents.policies.errors import PolicyError
from agents.scanner import acquire
from agents.scanner.coverage import Coverage
from agents.scanner.raycast import RayScene


@pytest.mark.parametrize("index,steps", [(1, 2), (4, 7)], ids=["lying", "standing"])
def test_on_the_candidates_the_sight_is_the_rendered_masks(prior, meshes, station, index, steps):
    cell, _, _ = station
    hyp = Hypothesis(index, steps, 0.0, 1.0)
    placed = prior.placed(hyp)
    part_id, pose, _ = prior.sets[index]
    mesh = Placement(yaw_deg=prior.yaw_deg(hyp), pose=pose).apply(meshes[part_id])
    centre = p_object_centre(mesh.vertices)
    rolled = prior._turned_masks(hyp)
    some = np.random.default_rng(1).choice(len(prior.views), 30, replace=False)
    group = index // prior.n_sub
    seen = 0
    for v in some:
        T = T_object_camera(cell, prior.views[v], centre)
        shown = prior.sight.shown(group, prior.yaw_deg(hyp), T)
        np.testing.assert_array_equal(shown, rolled[v])
        seen += int(np.unpackbits(shown).sum())
    assert seen > 100 and len(placed) == prior.config.n_samples


def test_off_the_grid_the_sight_is_a_rendering_of_the_turned_part(prior, meshes, station):
    cell, camera, _ = station
    hyp = Hypothesis(2, 5, 0.0, 1.0)  # lying, sub-yaw 20 deg, 5 table steps further
    part_id, pose, _ = prior.sets[hyp.index]
    mesh = Placement(yaw_deg=prior.yaw_deg(hyp), pose=pose).apply(meshes[part_id])
    coverage = Coverage(mesh, n_samples=prior.config.n_samples, seed=0, camera=camera,
                        scene=RayScene(mesh))  # fmt: skip
    centre = p_object_centre(mesh.vertices)
    off = View(77.0, 41.0, 0.52, 17.0, 3.0, -2.0)  # between the candidates' rings and steps
    T = T_object_camera(cell, off, centre)
    assert prior.nearest_views(cell, centre, [T]) == []
    rendered = coverage.visible_mask(T)
    shown = np.unpackbits(prior.sight.shown(hyp.index // prior.n_sub, prior.yaw_deg(hyp), T))
    assert rendered.sum() > 20
    # the samples of the turned rendering are the prior's turned back (sampling is per face)
    agree = (shown.astype(bool) == rendered).mean()
    assert agree >= 0.99, agree


def test_an_off_grid_scan_gives_views_evidence_and_a_format_2_prior_the_cloud(
    prior, meshes, station, tmp_path
):
    cell, camera, _ = station
    part_id = prior.sets[0][0]
    mesh = Placement(yaw_deg=40.0).apply(meshes[part_id])
    centre = p_object_centre(mesh.vertices)
    poses = [T_object_camera(cell, View(62.0 + 25.0 * k, 33.0 + 9.0 * k, 0.5, 13.0 + 95.0 * k),
                             centre) for k in range(3)]  # fmt: skip
    cloud = np.concatenate([acquire(mesh, T, camera).points for T in poses])
    estimator = CoverageEstimator(prior, Calibration.load())
    with_sight = estimator.features(cloud, 3, poses, cell)
    assert with_sight.evidence == "rays" and np.isfinite(with_sight.unexplained)
    # the same prior written as format 2 (no meshes) reads the same clouds from the cloud only
    prior.save(tmp_path / "p.npz", {})
    record = json.loads((tmp_path / "p.json").read_text())
    assert record["format"] == 3
    old = ShapePrior(prior.config, prior.points, prior.masks, prior.fields, prior.sets,
                     prior.views, prior.seat, prior.camera)  # fmt: skip
    old.save(tmp_path / "old.npz", {})
    assert json.loads((tmp_path / "old.json").read_text())["format"] == 2
    loaded = ShapePrior.load(tmp_path / "old.npz")
    assert loaded.sight is None
    cloud_only = CoverageEstimator(loaded, Calibration.load()).features(cloud, 3, poses, cell)
    assert cloud_only.evidence == "cloud" and np.isnan(cloud_only.unexplained)
    again = ShapePrior.load(tmp_path / "p.npz")
    np.testing.assert_array_equal(again.meshes.normals, prior.meshes.normals)
    assert CoverageEstimator(again, Calibration.load()).features(cloud, 3, poses, cell) == (
        with_sight
    )


def test_a_prior_whose_meshes_do_not_fit_its_groups_is_refused(prior, tmp_path):
    prior.save(tmp_path / "p.npz", {})
    with np.load(tmp_path / "p.npz") as npz:
        arrays = dict(npz)
    arrays["normals"] = arrays["normals"][:, :8]
    np.savez(tmp_path / "p.npz", **arrays)
    with pytest.raises(PolicyError, match="meshes"):
        ShapePrior.load(tmp_path / "p.npz")


def test_an_off_grid_scan_counts_as_seen_in_the_planners_gains(prior, meshes, station):
    """A scan from near a candidate, too far from it to match (the next view taken by hand or
    by another planner): what it showed of each hypothesis is cast, so that candidate's
    expected gain falls below what the cloud alone leaves it, and it is not proposed again."""
    cell, camera, _ = station
    part_id = prior.sets[0][0]
    mesh = Placement(yaw_deg=40.0).apply(meshes[part_id])
    centre = p_object_centre(mesh.vertices)
    first = int(np.argmax(prior._uniform))
    T_first = T_object_camera(cell, prior.views[first], centre)
    cloud = acquire(mesh, T_first, camera).points
    best = int(prior.ranking(cloud, [first])[0])
    near = prior.views[best]._replace(r_m=prior.views[best].r_m + 0.12)
    T_near = T_object_camera(cell, near, centre)
    assert prior.nearest_views(cell, centre, [T_near]) == []  # off the grid
    cloud = np.concatenate([cloud, acquire(mesh, T_near, camera).points])
    cloud_only = prior.expected_gain(cloud, [first])
    cast = prior.expected_gain(cloud, [first], [T_near])
    assert cast[best] < cloud_only[best] and np.all(cast <= cloud_only + 1e-9)
    assert int(prior.ranking(cloud, [first], [T_near])[0]) != best
