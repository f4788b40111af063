"""The coverage estimate and the stop rule against the real prior, cell and scanner."""

from __future__ import annotations

import json

import numpy as np
import pytest

from agents.common.assets import asset_path
from agents.env import make_env
from agents.env.actions import View
from agents.env.observation import p_object_centre
from agents.evaluation.planners import make_planner
from agents.inspection import Calibration, CoverageEstimator, StopConfig, stop_decision
from agents.inspection.calibration import CALIBRATION_FILE, Fit, fit_calibration
from agents.inspection.coverage import _quantiles, cloud_size


@pytest.fixture(scope="module")
def estimator() -> CoverageEstimator:
    return CoverageEstimator.default()


def test_before_any_scan_the_estimate_is_zero_and_the_stop_never_fires(estimator):
    estimate = estimator.estimate(np.zeros((0, 3)), 0)
    assert (estimate.value_pct, estimate.low_pct, estimate.high_pct) == (0.0, 0.0, 0.0)
    assert estimator.done(estimate) == (False, None)
    # even a stop bound above the goal does not stop before the first scan
    assert stop_decision(0, 99.0, StopConfig()) == (False, None)
    assert stop_decision(1, 99.0, StopConfig()) == (True, "estimate")
    assert stop_decision(10, 0.0, StopConfig(max_scans=10)) == (True, "scan_cap")


@pytest.mark.parametrize("bad", [{"goal_pct": 0.0}, {"confidence": 0.4}, {"interval": 1.0},
                                 {"max_scans": 0}])  # fmt: skip
def test_bad_stop_settings_are_refused_naming_the_field(bad):
    with pytest.raises(ValueError, match=next(iter(bad))):
        StopConfig(**bad)


def test_a_part_whose_far_side_was_never_seen_is_not_declared_done(estimator, motor_dir):
    """Five scans from the prior's candidates at one table angle (so one side of the part, at
    several heights): the near side is well covered, the far side never seen; the estimate
    must say so, and its interval must hold the truth."""
    env = make_env(motors=str(motor_dir), split="all", n_samples=4000, end_at_goal=False,
                   turntable="absolute")  # fmt: skip
    u = env.unwrapped
    env.reset(seed=0, options={"motor_index": 0})
    one_side = [v for v in estimator.prior.views if v.turntable_deg == 0.0]
    for view in one_side[:5]:
        env.step(u.action_for(view))
    estimate = estimator.estimate(u.cloud(), u.scans, u.T_object_scans, u.cell)
    truth = u.psi
    env.close()
    assert u.scans == 5 and truth < 80.0
    assert estimate.evidence == "views"
    assert not estimator.done(estimate).done
    assert estimate.stop_low_pct < 90.0 and estimate.value_pct < 85.0
    assert estimate.low_pct - 2.0 <= truth <= estimate.high_pct + 2.0, (estimate, truth)


def test_off_the_candidates_the_scans_are_ray_cast_and_without_meshes_the_cloud_counts(
    estimator, motor_dir
):
    """Three scans off the candidates' grid (as a PPO policy takes them): with the prior's
    meshes what each showed of each hypothesis is ray cast ("rays" evidence, near the truth);
    the same prior without them (format 2) has only the cloud and a wider interval."""
    from agents.planning.shape_prior import ShapePrior

    env = make_env(motors=str(motor_dir), split="all", n_samples=4000, end_at_goal=False,
                   turntable="absolute")  # fmt: skip
    u = env.unwrapped
    env.reset(seed=0, options={"motor_index": 0})
    for phi, theta, turn in ((70, 30, 15.0), (90, 45, 135.0), (110, 30, 255.0)):
        env.step(u.action_for(View(phi, theta, 0.6, turn)))
    cloud, scans, poses, truth = u.cloud(), u.scans, u.T_object_scans, u.psi
    p = estimator.prior
    assert p.nearest_views(u.cell, p_object_centre(cloud), poses) == []  # between table steps
    seen = estimator.estimate(cloud, scans, poses, u.cell)
    old = ShapePrior(p.config, p.points, p.masks, p.fields, p.sets, p.views, p.seat, p.camera)
    cloud_only = CoverageEstimator(old, estimator.calibration).estimate(cloud, scans, poses,
                                                                        u.cell)  # fmt: skip
    env.close()
    assert seen.evidence == "rays" and np.isfinite(seen.unexplained)
    assert abs(seen.value_pct - truth) < 4.0 and seen.low_pct <= truth <= seen.high_pct, (
        seen, truth)  # fmt: skip
    assert cloud_only.evidence == "cloud" and not estimator.done(cloud_only).done
    assert cloud_only.high_pct - cloud_only.low_pct > seen.high_pct - seen.low_pct
    c = estimator.calibration
    assert c.sigma("cloud", 1.0, 4.0) > c.sigma("views", 1.0, 4.0)


def test_the_estimate_follows_the_truth_scan_by_scan_on_unseen_parts(estimator, motor_dir):
    planner = make_planner("shape_prior", stop="estimate")
    env = make_env(motors=str(motor_dir), split="all", n_samples=4000, end_at_goal=False)
    u = env.unwrapped
    errors, inside = [], []
    for index in range(2):
        obs, info = env.reset(seed=index, options={"motor_index": index})
        planner.begin_episode(u, index)
        while (action := planner.act(obs, info)) is not None:
            obs, _, terminated, truncated, info = env.step(action)
            if terminated or truncated:
                break
        planner.finish()
        for e in planner.estimates:
            errors.append(abs(e["value_pct"] - e["truth_pct"]))
            inside.append(e["low_pct"] <= e["truth_pct"] <= e["high_pct"])
        assert planner.stop_reason in ("estimate", "scan_cap")
        assert planner.estimates[-1]["truth_pct"] >= 90.0 or planner.stop_reason == "scan_cap"
    env.close()
    assert np.median(errors) < 4.0, errors
    assert np.mean(inside) >= 0.6, inside


def test_the_calibration_recovers_a_known_bias_and_meets_its_stop_target():
    rng = np.random.default_rng(0)
    rows = {k: [] for k in ("raw", "spread", "fit_mm", "truth", "episode", "group", "scan",
                            "evidence")}  # fmt: skip
    for e in range(300):
        truth = np.minimum(100.0, np.cumsum(rng.uniform(5, 30, 10)))
        spread = rng.uniform(0.5, 4.0, 10)
        raw = (truth + 6.0 + rng.normal(0.0, 1.0, 10) * spread) / 1.02
        for k in range(10):
            for key, value in (
                ("raw", raw[k]),
                ("spread", spread[k]),
                ("fit_mm", 3.0),
                ("truth", truth[k]),
                ("episode", e),
                ("group", (e // 3) % 3),
                ("scan", k + 1),
                ("evidence", ("views", "rays", "cloud")[e % 3]),
            ):
                rows[key].append(value)
    c = fit_calibration({k: np.asarray(v) for k, v in rows.items()}, premature_target=0.01)
    # the value undoes the bias: 1.02 x raw - 6 is the truth up to the noise
    assert c.value("views", 80.0, 1.0, 3.0, 5) == pytest.approx(1.02 * 80.0 - 6.0, abs=1.5)
    assert c.fits["views"].s1 > 0.5 and c.quantile("views", 0.05) < 0 < c.quantile("views", 0.95)
    assert c.fits["views"].stop_k > 0.0
    # a part the library fits worse than the calibration parts gets a wider scale
    wider = c.sigma("views", 2.0, c.fit_ref_mm + 4.0) / c.sigma("views", 2.0, c.fit_ref_mm)
    assert wider == pytest.approx(1.0 + 4.0 * c.widen_per_mm) and wider > 1.2
    with pytest.raises(ValueError, match="evidence"):
        fit_calibration({k: np.asarray(v)[:12] for k, v in rows.items()})


def test_a_second_reading_of_a_scan_counts_once_in_what_is_pooled():
    """An off-grid scan is read with ``rays`` and again, as a prior without meshes reads it,
    with ``cloud`` (``primary`` False): the pooled fit reference is the scans' own, and the
    unexplained share's limit is the rendered views' alone."""
    rng = np.random.default_rng(1)
    n = 600
    evidence = np.array(["views", "rays"] * (n // 2))
    base = {"raw": rng.uniform(20, 95, n), "spread": rng.uniform(0.5, 3.0, n),
            "fit_mm": np.where(evidence == "views", 4.0, 6.0), "truth": rng.uniform(20, 95, n),
            "episode": np.arange(n) // 10, "group": (np.arange(n) // 10) % 3,
            "scan": np.arange(n) % 10 + 1, "evidence": evidence,
            "unexplained": np.where(evidence == "views", 0.2, 0.6),
            "primary": np.ones(n, dtype=bool)}  # fmt: skip
    again = {**base, "evidence": np.full(n, "cloud"), "fit_mm": np.full(n, 20.0),
             "primary": np.zeros(n, dtype=bool)}  # fmt: skip
    again["episode"] = base["episode"] + n
    both = {k: np.concatenate([base[k], again[k]]) for k in base}
    once = fit_calibration({**both, "primary": np.ones(2 * n, dtype=bool)})
    c = fit_calibration(both)
    assert c.fit_ref_mm == pytest.approx(5.0) and once.fit_ref_mm > 5.0
    assert c.unexplained_limit() == pytest.approx(0.2)


def test_a_calibration_without_a_rays_fit_reads_off_grid_scans_from_the_cloud(
    estimator, motor_dir, tmp_path
):
    raw = json.loads(asset_path("inspection", CALIBRATION_FILE).read_text())
    del raw["fits"]["rays"]
    (tmp_path / "old.json").write_text(json.dumps(raw))
    old = CoverageEstimator(estimator.prior, Calibration.load(tmp_path / "old.json"))
    env = make_env(motors=str(motor_dir), split="all", n_samples=4000, end_at_goal=False,
                   turntable="absolute")  # fmt: skip
    u = env.unwrapped
    env.reset(seed=0, options={"motor_index": 0})
    env.step(u.action_for(View(80, 40, 0.6, 15.0)))  # between the candidates' table steps
    args = (u.cloud(), u.scans, u.T_object_scans, u.cell)
    env.close()
    assert estimator.estimate(*args).evidence == "rays"
    assert old.estimate(*args).evidence == "cloud"


def test_the_shipped_calibration_loads_and_names_what_it_was_fitted_on():
    c = Calibration.load()
    assert c.record["episodes"] >= 50 and "vpp-calibrate-estimate" in c.record["command"]
    assert 1 <= c.record["fixed_n"] <= 10 and c.record["change_pct"] > 0.0


def test_the_cloud_size_is_its_box_volume_along_its_own_axes_whatever_strays_and_turns():
    rng = np.random.default_rng(1)
    box = rng.uniform(0.0, 1.0, (4000, 3)) * [0.20, 0.12, 0.08]
    expected = np.log(0.96**3 * 0.20 * 0.12 * 0.08)  # the 2-98 % range of a uniform side
    assert cloud_size(box) == pytest.approx(expected, abs=0.05)
    c, s = np.cos(0.7), np.sin(0.7)
    turned = box @ np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]).T + [0.3, -0.2, 0.1]
    assert cloud_size(turned) == pytest.approx(cloud_size(box), abs=0.02)
    strays = np.vstack([box, rng.uniform(-2.0, 2.0, (20, 3))])  # flying pixels: 0.5 %
    assert cloud_size(strays) == pytest.approx(cloud_size(box), abs=0.1)
    assert cloud_size(box * 0.8) == pytest.approx(cloud_size(box) + 3 * np.log(0.8), abs=0.02)
    flat = box * [1.0, 1.0, 0.0]  # no thickness: at least 1 mm, not -inf
    assert np.isfinite(cloud_size(flat)) and np.isnan(cloud_size(box[:3]))


@pytest.mark.parametrize("n", [1, 2, 4, 51, 2048])
def test_the_fast_quantile_is_numpys_linear_quantile_to_the_bit(n):
    x = np.random.default_rng(n).normal(size=(3, n))
    qs = (0.0, 0.02, 0.3, 0.5, 0.95, 0.98, 1.0)
    for q, found, first in zip(qs, _quantiles(x, qs), _quantiles(x[0], qs), strict=True):
        np.testing.assert_array_equal(found, np.quantile(x, q, axis=-1))
        assert first == np.quantile(x[0], q)


def test_the_calibration_corrects_a_size_bias_and_is_less_sure_of_small_and_standing_parts():
    rng = np.random.default_rng(0)
    rows = {k: [] for k in ("raw", "spread", "fit_mm", "size", "standing", "truth", "episode",
                            "group", "scan", "evidence")}  # fmt: skip
    for e in range(400):
        size = rng.uniform(-7.5, -6.0)  # ln m^3: parts of 0.55 to 2.5 litres of box
        standing = float(e % 5 == 0)
        truth = np.minimum(100.0, np.cumsum(rng.uniform(5, 30, 10)))
        spread = rng.uniform(0.5, 3.0, 10)
        noise = 0.5 + 2.0 * max(0.0, -6.75 - size) + 1.5 * standing  # less sure of these
        raw = truth - 2.0 * (size + 6.75) + rng.normal(0.0, noise, 10)  # small parts read high
        for k in range(10):
            for key, value in (("raw", raw[k]), ("spread", spread[k]), ("fit_mm", 3.0),
                               ("size", size), ("standing", standing), ("truth", truth[k]),
                               ("episode", e),
                               ("group", e % 4), ("scan", k + 1),
                               ("evidence", ("views", "rays", "cloud")[e % 3])):  # fmt: skip
                rows[key].append(value)
    c = fit_calibration({k: np.asarray(v) for k, v in rows.items()}, premature_target=0.02)
    assert c.size_range[0] < c.size_ref < c.size_range[1]
    for size in (-7.3, -6.75, -6.2):  # the bias undone on every size
        assert c.value("views", 80.0, 1.0, 3.0, 5, size) == pytest.approx(
            80.0 + 2.0 * (size + 6.75), abs=1.0)
    assert c.fits["views"].s2 > 0.5 and c.fits["views"].s3 > 0.5
    assert c.sigma("views", 1.0, 3.0, -7.3) > 1.5 * c.sigma("views", 1.0, 3.0, -6.2)
    assert c.sigma("views", 1.0, 3.0, -6.2, 1.0) > 1.5 * c.sigma("views", 1.0, 3.0, -6.2, 0.0)
    # beyond the calibration parts' sizes nothing is extrapolated; unknown size: their median
    assert c.value("views", 80.0, 1.0, 3.0, 5, -20.0) == c.value("views", 80.0, 1.0, 3.0, 5,
                                                                 c.size_range[0])  # fmt: skip
    assert c.value("views", 80.0, 1.0, 3.0, 5) == c.value("views", 80.0, 1.0, 3.0, 5, c.size_ref)


def test_a_calibration_written_before_the_size_reads_as_one_without_it(tmp_path):
    old = Calibration(fits={"views": Fit(coef=(1.0, 1.0, 0.0, 0.0, 0.0, 0.0)),
                            "cloud": Fit(coef=(2.0, 1.0, 0.0, 0.0, 0.0, 0.0))})  # fmt: skip
    old.save(tmp_path / "old.json")
    text = (tmp_path / "old.json").read_text()
    import json

    raw = json.loads(text)
    for name in ("size_range", "size_ref", "unexplained_ref", "widen_per_unexplained"):
        raw.pop(name)
    for fit in raw["fits"].values():
        fit.pop("s2")
        fit.pop("s3")
    (tmp_path / "old.json").write_text(json.dumps(raw))
    c = Calibration.load(tmp_path / "old.json")
    assert c.value("views", 50.0, 1.0, 3.0, 4, -6.5) == pytest.approx(51.0)
    assert c.sigma("views", 1.0, 3.0, -9.0, 1.0) == c.sigma("views", 1.0, 3.0)
    # nor does surface the views should have shown widen it
    assert c.sigma("views", 1.0, 3.0, unexplained=0.9) == c.sigma("views", 1.0, 3.0)


def test_surface_the_views_should_have_shown_widens_the_scale_beyond_the_calibration_share():
    rng = np.random.default_rng(3)
    n = 2000
    truth = rng.uniform(20.0, 100.0, n)
    samples = {"raw": truth + rng.normal(0.0, 2.0, n), "spread": rng.uniform(0.5, 3.0, n),
               "fit_mm": np.full(n, 5.0), "truth": truth, "episode": np.arange(n) // 10,
               "group": np.zeros(n, int), "scan": np.arange(n) % 10 + 1,
               "evidence": np.where(np.arange(n) % 2, "views",
                                    np.where(np.arange(n) % 4, "cloud", "rays")),
               "unexplained": np.where(np.arange(n) % 2, rng.uniform(0.1, 0.5, n), np.nan)}
    c = fit_calibration(samples, widen_per_unexplained=10.0)
    assert c.unexplained_ref == pytest.approx(0.46, abs=0.02)  # the 90 % quantile of U(0.1, 0.5)
    base = c.sigma("views", 1.0, 5.0)
    assert c.sigma("views", 1.0, 5.0, unexplained=c.unexplained_ref - 0.2) == base
    assert c.sigma("views", 1.0, 5.0, unexplained=float("nan")) == base
    assert c.sigma("views", 1.0, 5.0, unexplained=c.unexplained_ref + 0.2) == pytest.approx(
        3.0 * base)  # fmt: skip
    assert c.widening(5.0, c.unexplained_ref + 0.1) == pytest.approx(2.0)
    # without the share among the samples nothing widens by it
    c = fit_calibration({k: v for k, v in samples.items() if k != "unexplained"})
    assert c.widen_per_unexplained == 0.0
    # a share that grows with the part's size: the limit grows with it (a larger part of the
    # family may leave more unexplained), and is the same at the clipped ends
    size = rng.uniform(-7.0, -5.0, n)
    share = 0.3 + 0.1 * (size + 6.0) + rng.uniform(-0.05, 0.05, n)
    c = fit_calibration({**samples, "size": size,
                         "unexplained": np.where(np.arange(n) % 2, share, np.nan)})  # fmt: skip
    assert c.unexplained_per_size == pytest.approx(0.1, abs=0.01)
    assert c.unexplained_limit(-6.0) == pytest.approx(0.34, abs=0.01)  # + the 90 % residual
    assert c.unexplained_limit(-5.2) - c.unexplained_limit(-6.8) == pytest.approx(0.16, abs=0.02)
    assert c.unexplained_limit(0.0) == c.unexplained_limit(c.size_range[1])
    assert c.sigma("views", 1.0, 5.0, -5.2, 0.0, 0.40) == c.sigma("views", 1.0, 5.0, -5.2)
    assert c.sigma("views", 1.0, 5.0, -6.8, 0.0, 0.40) > 2.0 * c.sigma("views", 1.0, 5.0, -6.8)


def test_a_part_of_another_product_is_not_taken_for_a_motor(estimator, motor_dir, tmp_path):
    """A pump scanned from the same candidate views as a motor: the pump's best library
    explanation puts surface where the views saw none, so its share of unexplained surface is
    higher, beyond the calibration's, its shape is not known and its interval wider; the
    motor's shape is known."""
    from agents.evaluation.foreign_parts import write_foreign_parts

    foreign = write_foreign_parts(tmp_path / "foreign", 1, seed=2)
    views = [estimator.prior.views[i] for i in np.argsort(-estimator.prior._uniform)[:3]]
    found = {}
    for name, folder in (("motor", motor_dir), ("pump", foreign)):
        env = make_env(motors=str(folder), split="all", n_samples=4000, end_at_goal=False,
                       turntable="absolute")  # fmt: skip
        u = env.unwrapped
        env.reset(seed=0, options={"motor_index": 0})
        for view in views:
            env.step(u.action_for(view))
        found[name] = (estimator.estimate(u.cloud(), u.scans, u.T_object_scans, u.cell), u.psi)
        env.close()
    (motor, motor_truth), (pump, pump_truth) = found["motor"], found["pump"]
    assert motor.evidence == pump.evidence == "views"
    assert motor.known and not pump.known, (motor, pump)
    limit = estimator.calibration.unexplained_limit()  # at the calibration parts' median size
    assert pump.unexplained > limit + 0.1 and motor.unexplained < limit - 0.1, (pump, motor)
    assert pump.high_pct - pump.low_pct > 2.0 * (motor.high_pct - motor.low_pct)
    assert pump.low_pct <= pump_truth <= pump.high_pct, (pump, pump_truth)
    assert motor.low_pct - 2.0 <= motor_truth <= motor.high_pct + 2.0, (motor, motor_truth)
    assert not estimator.done(pump).done


def test_the_model_free_stops_are_tuned_on_each_scan_once(tmp_path):
    """Samples without the default planner (tuned on all agents) whose off-grid scans are read
    twice: the second reading (``primary`` False) must not pass for a scan that added nothing."""
    from agents.evaluation.estimate_calibration import main, merge_samples, tune_change_pct

    rng = np.random.default_rng(4)
    rows = {k: [] for k in ("raw", "spread", "fit_mm", "truth", "episode", "group", "scan",
                            "evidence", "voxels", "agent", "primary")}  # fmt: skip
    for e in range(60):
        truth = np.minimum(99.0, np.cumsum(rng.uniform(8, 25, 10)))
        voxels = np.cumsum(rng.integers(200, 2000, 10))
        for k in range(10):
            for evidence, primary in (("rays", True), ("cloud", False)):
                value = truth[k] + rng.normal(0.0, 2.0)
                for key, v in (("raw", value), ("spread", 1.0), ("fit_mm", 5.0),
                               ("truth", truth[k]), ("episode", e), ("group", e % 3),
                               ("scan", k + 1), ("evidence", evidence), ("voxels", voxels[k]),
                               ("agent", "ppo_dense_3t1r"), ("primary", primary)):  # fmt: skip
                    rows[key].append(v)
        for k in range(10):  # a few views rows, so that every evidence has a fit
            for key, v in (("raw", truth[k]), ("spread", 1.0), ("fit_mm", 5.0),
                           ("truth", truth[k]), ("episode", 100 + e), ("group", e % 3),
                           ("scan", k + 1), ("evidence", "views"), ("voxels", voxels[k]),
                           ("agent", "heuristic"), ("primary", True)):  # fmt: skip
                rows[key].append(v)
    np.savez(tmp_path / "s.npz", **{k: np.asarray(v) for k, v in rows.items()})
    assert main(["--from-samples", str(tmp_path / "s.npz"), "--out", str(tmp_path / "c.json")]) == 0
    record = Calibration.load(tmp_path / "c.json").record
    samples = merge_samples([tmp_path / "s.npz"])
    once = {k: v[samples["primary"]] for k, v in samples.items()}
    assert record["change_pct"] == tune_change_pct(once, 90.0) > 0.0
    assert record["scans"] == int(samples["primary"].sum())
