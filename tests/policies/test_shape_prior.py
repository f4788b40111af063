"""The shape prior: its rolled masks are renderings, its fit finds how a part lies, it loads
what it saved, and its planner's second view follows the cloud."""

from dataclasses import replace

import numpy as np
import pytest

from agents.env import make_env
from agents.env.actions import T_base_camera, T_object_camera
from agents.env.observation import p_object_centre
from agents.env.placement import NOMINAL, Placement
from agents.evaluation.planners import ServedPlanner
from agents.planning.shape_prior import (
    Hypothesis,
    ShapePrior,
    ShapePriorPlanner,
)
from agents.planning.shape_prior.build import main
from agents.planning.shape_prior.fields import Occupancy
from agents.policies.load import PolicyError
from agents.scanner import acquire
from agents.scanner.coverage import Coverage
from agents.scanner.raycast import RayScene


def test_a_part_turned_by_table_steps_shows_each_view_what_its_rolled_masks_say(
    prior, meshes, station
):
    cell, camera, _ = station
    part_id, pose, sub = prior.sets[1]  # lying, turned 10 deg
    assert (pose, sub) == ("side", 10.0)
    mesh = Placement(yaw_deg=sub + 2 * 30.0).apply(meshes[part_id])
    coverage = Coverage(mesh, n_samples=prior.config.n_samples, seed=0, camera=camera,
                        scene=RayScene(mesh))  # fmt: skip
    centre = p_object_centre(mesh.vertices)
    rolled = np.unpackbits(prior._turned_masks(Hypothesis(1, 2, 0.0, 1.0)), axis=1)
    rng = np.random.default_rng(0)
    some = rng.choice(len(prior.views), 40, replace=False)
    rendered = [coverage.visible_mask(T_object_camera(cell, prior.views[v], centre)) for v in some]
    assert np.asarray(rendered).any(axis=1).sum() > 10  # views that see something
    np.testing.assert_array_equal(rolled[some, : prior.config.n_samples], np.asarray(rendered))


@pytest.mark.parametrize("placement", [Placement(yaw_deg=100.0), Placement(yaw_deg=250.0,
                         pose="standing")], ids=["lying", "standing"])  # fmt: skip
def test_one_scan_of_a_library_part_tells_which_part_and_how_it_lies(
    prior, meshes, station, placement
):
    cell, camera, _ = station
    part_id = prior.sets[0][0]
    mesh = placement.apply(meshes[part_id])
    view = prior.views[int(np.argmax(prior._uniform))]  # the prior's first view
    scan = acquire(mesh, T_object_camera(cell, view, p_object_centre(mesh.vertices)), camera)
    best = prior.hypotheses(scan.points)[0]
    found_id, pose, sub = prior.sets[best.index]
    yaw = (sub + best.steps * prior.step_deg) % 360.0
    assert found_id == part_id and pose == placement.pose
    if pose == "side":  # standing, the yaw about its own axis is barely visible
        assert min(abs(yaw - placement.yaw_deg), 360.0 - abs(yaw - placement.yaw_deg)) <= 10.0


def test_a_saved_prior_loads_the_same_and_refuses_another_scanner(prior, station, tmp_path):
    path = tmp_path / "prior.npz"
    prior.save(path, {"note": "test"})
    again = ShapePrior.load(path)
    np.testing.assert_array_equal(again.masks, prior.masks)
    cloud = np.random.default_rng(1).uniform([-0.1, -0.05, 0.0], [0.1, 0.05, 0.15], (300, 3))
    np.testing.assert_array_equal(again.ranking(cloud, [3]), prior.ranking(cloud, [3]))
    cell, camera, _ = station
    again.check(cell, camera)
    with pytest.raises(PolicyError, match="rebuild"):
        again.check(cell, camera.replace(name="zivid2_m70"))
    path.write_bytes(b"not an npz")
    with pytest.raises(PolicyError, match="not a shape prior"):
        ShapePrior.load(path)


def test_the_planner_reads_the_cloud_its_second_view_follows_a_turned_part(prior, motor_dir):
    """The first decision sees an empty cloud, so it cannot depend on the part; the second
    sees the first scan, and must change when the part lies turned on the table."""
    env = make_env(motors=str(motor_dir), split="all", n_samples=1000)
    u = env.unwrapped
    planner = ServedPlanner(ShapePriorPlanner(prior))
    views = []
    for placement in (NOMINAL, Placement(yaw_deg=90.0)):
        obs, info = env.reset(seed=0, options={"motor_index": 3, "placement": placement})
        planner.begin_episode(u, 0)
        first = planner.act(obs, info)
        obs, _, _, _, info = env.step(first)
        assert info["reachable"]
        views.append((first, u.mapper.to_view(planner.act(obs, info), u.ranges)))
    env.close()
    (first_n, nominal), (first_t, turned) = views
    np.testing.assert_array_equal(first_n, first_t)
    assert nominal != turned, nominal


def test_the_build_command_writes_a_prior_and_refuses_bad_arguments(motor_dir, tmp_path, capsys):
    out = tmp_path / "p.npz"
    assert main(["--motors", str(motor_dir), "--parts", "1", "--samples", "64", "--out",
                 str(out)]) == 0  # fmt: skip
    assert len(ShapePrior.load(out).sets) == 6  # one part, two poses, three sub-yaws
    for bad in (["--samples", "60"], ["--parts", "0"], ["--motors", str(tmp_path / "none")]):
        with pytest.raises(SystemExit) as exit_:
            main(["--motors", str(motor_dir), "--out", str(out), *bad])
        assert exit_.value.code == 2
        assert "vpp-build-prior: error" in capsys.readouterr().err
    with pytest.raises(SystemExit) as exit_:
        main(["--motors", str(motor_dir), "--out", str(tmp_path / "p.zip")])
    assert exit_.value.code == 2


def test_a_prior_is_built_from_a_folder_of_a_users_parts_in_their_units(tmp_path, capsys):
    from agents.evaluation.foreign_parts import write_foreign_parts

    folder = write_foreign_parts(tmp_path / "parts", 3, seed=4)  # millimetre STLs
    out = tmp_path / "mine.npz"
    assert main(["--motors", str(folder), "--units", "mm", "--parts", "1", "--samples", "64",
                 "--out", str(out)]) == 0  # fmt: skip
    prior = ShapePrior.load(out)
    assert len(prior.sets) == 6 and prior.sets[0][0].startswith("parts/")
    with pytest.raises(SystemExit) as exit_:  # millimetres read as metres: 100 m parts
        main(["--motors", str(folder), "--units", "m", "--parts", "1", "--out", str(out)])
    assert exit_.value.code == 2 and "units 'm'" in capsys.readouterr().err


def test_a_scan_pose_is_matched_to_the_candidate_it_was_taken_from(prior, station):
    """The service knows a scan by the joints and table angle it was taken at: through the
    arm's kinematics it must come back to the candidate the prior proposed."""
    cell, _, _ = station
    centre = np.array([0.0, 0.0, 0.08])
    found = []
    for k in (5, 100, 250):
        view = prior.views[k]
        solutions = cell.ik(T_base_camera(cell, view, centre))
        assert solutions, view
        T_object_scan = cell.fk_object(solutions[0], view.turntable_deg)
        found += prior.nearest_views(cell, centre, [T_object_scan])
    assert found == [5, 100, 250]
    far = np.eye(4)
    far[:3, 3] = [3.0, 0.0, 0.0]  # nowhere near a candidate: nothing counted as seen
    assert prior.nearest_views(cell, centre, [far]) == []


def test_a_scan_that_saw_nothing_is_not_proposed_again(prior):
    first = int(prior.ranking(np.empty((0, 3)), [])[0])
    assert int(prior.ranking(np.empty((0, 3)), [first])[0]) != first


def _exact_fits(prior, cloud):
    """Brute force: every part-and-pose at every yaw, the mean clipped distance of the fit
    points to its samples by a k-d tree (what the distance fields stand in for)."""
    from scipy.spatial import cKDTree

    from agents.common.frames import rot_z

    cfg = prior.config
    fit = cloud[np.random.default_rng(0).permutation(len(cloud))[: cfg.fit_points]]
    n_sub = len(cfg.sub_yaws_deg)
    fits = {}
    for g, points in enumerate(prior.points):
        tree = cKDTree(points)
        for j in range(n_sub * prior.n_turns):
            yaw = cfg.sub_yaws_deg[j % n_sub] + prior.step_deg * (j // n_sub)
            d = tree.query(fit @ rot_z(yaw)[:3, :3], distance_upper_bound=cfg.fit_clip_m)[0]
            fits[g, j] = float(np.minimum(d, cfg.fit_clip_m).mean())
    return fits


def test_the_distance_fields_fit_a_cloud_as_the_samples_themselves_do(prior, meshes, station):
    """The fit read from the fields (screened, then interpolated) must find the clamping an
    exact fit finds, with nearly its value: fails on a swapped axis, a wrong origin or a yaw
    turned the wrong way."""
    cell, camera, _ = station
    part_id = prior.sets[0][0]
    for placement in (Placement(yaw_deg=130.0), Placement(yaw_deg=20.0, pose="standing")):
        mesh = placement.apply(meshes[part_id])
        view = prior.views[int(np.argmax(prior._uniform))]
        cloud = acquire(mesh, T_object_camera(cell, view, p_object_centre(mesh.vertices)),
                        camera).points  # fmt: skip
        exact = _exact_fits(prior, cloud)
        (g, j), best = min(exact.items(), key=lambda item: item[1])
        found = prior.hypotheses(cloud)[0]
        assert (found.index // prior.n_sub, found.index % prior.n_sub + prior.n_sub * found.steps) \
            == (g, j)  # fmt: skip
        assert abs(found.fit_m - best) < 0.0015, (found.fit_m, best)


@pytest.mark.parametrize("reach", [1, 2, 3])
def test_a_sample_is_covered_exactly_when_a_cloud_point_lies_within_reach_voxels(prior, reach):
    """The occupancy grid's dilation (along z on the flat grid, then y and x) against the
    definition: a sample counts as seen when some cloud point's voxel is within ``reach``
    voxels of its own along every axis. Fails on a shift that wraps into the next z row."""
    rng = np.random.default_rng(reach)
    config = replace(prior.config, seen_reach=reach)
    voxel = config.seen_voxel_m
    lift = np.array([0.0, 0.0, 0.08], np.float32)  # above the seat: inside the prior's bound
    cloud = rng.uniform(-0.05, 0.05, (300, 3)).astype(np.float32) + lift
    occupancy = Occupancy(cloud, config, prior._bound)
    samples = rng.uniform(-0.07, 0.07, (4000, 3)).astype(np.float32) + lift
    cells = np.floor(cloud / voxel).astype(np.int64)  # as the grid voxelises the cloud
    at = np.floor(samples * np.float32(1.0 / voxel)).astype(np.int64)
    expected = (np.abs(at[:, None, :] - cells[None]).max(axis=-1) <= reach).any(axis=1)
    assert 0.05 < expected.mean() < 0.95
    np.testing.assert_array_equal(occupancy.covers(samples), expected)
    # grown from a narrower reach within its margin: the same grid
    narrow = Occupancy(cloud, replace(config, seen_reach=reach - 1), prior._bound, margin=reach)
    np.testing.assert_array_equal(narrow.grown(1).covers(samples), expected)
    with pytest.raises(ValueError, match="margin"):
        narrow.grown(2)


def test_a_stray_point_far_away_neither_breaks_nor_bloats_a_decision(prior):
    cloud = prior.placed(Hypothesis(0, 3, 0.0, 1.0))[:300].astype(np.float64)
    stray = np.vstack([cloud, [[1e6, -1e6, 5e5]], [[3.0, 0.0, 0.0]]])
    gain = prior.expected_gain(stray, [1])
    assert np.isfinite(gain).all() and gain.max() > 0
    np.testing.assert_array_equal(np.argsort(-gain)[:5], np.argsort(-prior.expected_gain(
        cloud, [1]))[:5])  # fmt: skip


def test_a_prior_of_the_earlier_format_is_refused_with_the_way_out(prior, tmp_path):
    import json

    path = tmp_path / "old.npz"
    prior.save(path, {})
    record = json.loads(path.with_suffix(".json").read_text())
    record["format"] = 1
    path.with_suffix(".json").write_text(json.dumps(record))
    with pytest.raises(PolicyError, match=r"format 1.*rebuild"):
        ShapePrior.load(path)


def test_the_decision_bench_prints_the_shipped_priors_decision_time():
    """``bench/decision_bench.py`` (the figures of docs/results.md) runs, short, and refuses a
    policy it does not know."""
    import subprocess
    import sys
    from pathlib import Path

    bench = Path(__file__).resolve().parents[2] / "bench" / "decision_bench.py"
    run = subprocess.run([sys.executable, str(bench), "--scans", "2", "--policies", "shape_prior"],
                         capture_output=True, text=True, timeout=600)  # fmt: skip
    assert run.returncode == 0, run.stderr[-2000:]
    row = next(line for line in run.stdout.splitlines() if line.startswith("| shape_prior |"))
    stage, total = (cell.split(" / ") for cell in row.strip("|").split("|")[2:4])
    assert 0.0 < float(stage[0]) <= float(total[0])
    bad = subprocess.run([sys.executable, str(bench), "--policies", "nope"],
                         capture_output=True, text=True, timeout=600)  # fmt: skip
    assert bad.returncode == 2 and "nope" in bad.stderr
