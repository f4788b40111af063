"""The condition report's parts on their own: the similarity fit, the alignment of a reference
to a moved copy of itself, the tag model's fit and threshold, the model file."""

from __future__ import annotations

import json

import numpy as np
import pytest

from agents.common.frames import rot_z
from agents.inspection.alignment import align, umeyama
from agents.inspection.condition_model import ConditionModel, fit_tag
from agents.inspection.references import AtlasConfig, ReferenceAtlas


@pytest.fixture(scope="module")
def small_atlas(tmp_path_factory) -> ReferenceAtlas:
    config = AtlasConfig(per_family=2, n_samples=4096)
    return ReferenceAtlas.default(config, tmp_path_factory.mktemp("atlas"))


def test_umeyama_recovers_a_known_similarity():
    rng = np.random.default_rng(0)
    src = rng.normal(size=(200, 3))
    R = rot_z(37.0)[:3, :3] @ rot_z(-80.0)[:3, :3].T
    s, t = 1.3, np.array([0.1, -0.2, 0.05])
    s_hat, R_hat, t_hat = umeyama(src, s * src @ R.T + t)
    assert s_hat == pytest.approx(s, rel=1e-9)
    assert np.allclose(R_hat, R, atol=1e-9) and np.allclose(t_hat, t, atol=1e-9)


def test_the_atlas_is_cached_and_read_back_the_same(small_atlas, tmp_path):
    assert len(small_atlas) == 4 and {r.name.split("/")[0] for r in small_atlas.references} == {
        "classic", "offset"}  # fmt: skip
    path = tmp_path / "atlas.npz"
    small_atlas.save(path)
    again = ReferenceAtlas.load(path, small_atlas.config)
    for a, b in zip(small_atlas.references, again.references, strict=True):
        assert a.name == b.name and np.array_equal(a.labels, b.labels)
        assert np.allclose(a.points, b.points, atol=1e-6)
    with pytest.raises(ValueError, match="other settings"):
        ReferenceAtlas.load(path, AtlasConfig(per_family=3, n_samples=4096))


def test_a_reference_turned_scaled_and_moved_is_aligned_back(small_atlas):
    ref = small_atlas.references[1]
    # the part as a cell would see it: turned 30 deg on the table, 1.1x, shifted; its top half
    R = rot_z(30.0)[:3, :3]
    part = (ref.points * 1.1) @ R.T + np.array([0.01, -0.02, 0.0])
    part = part[part[:, 2] > np.median(part[:, 2])]
    start = rot_z(40.0)[:3, :3].T  # a clamping 10 deg off, as the prior may give it
    best = align(small_atlas, part, [start])[0]
    assert best.reference == 1
    assert best.scale == pytest.approx(1 / 1.1, rel=0.01)
    assert best.residual_m < 5e-4
    assert np.allclose(best.to_object(best.to_reference(part)), part, atol=1e-9)


def test_a_tag_model_separates_separable_evidence_at_the_precision_asked():
    rng = np.random.default_rng(1)
    y = rng.random(300) < 0.2
    rows = [{"near": float(v), "noise": float(n)}
            for v, n in zip(np.where(y, 0.2, 0.9) + rng.normal(0, 0.05, 300),
                            rng.normal(size=300), strict=True)]  # fmt: skip
    model, cv = fit_tag(rows, list(y), ("near", "noise"), precision=0.95)
    assert cv["precision"] >= 0.95 and cv["recall"] > 0.95
    assert model.probability({"near": 0.2, "noise": 0.0}) > 0.9
    assert model.probability({"near": 0.9, "noise": 0.0}) < 0.1


def test_a_tag_that_cannot_reach_the_precision_is_never_said():
    rng = np.random.default_rng(2)
    rows = [{"x": float(v)} for v in rng.normal(size=200)]
    model, cv = fit_tag(rows, list(rng.random(200) < 0.3), ("x",), precision=0.95)
    assert model.threshold == 1.0 and np.isnan(cv["precision"])


def test_the_model_file_round_trips_and_a_bad_one_is_refused(tmp_path):
    rows = [{"x": float(v)} for v in np.linspace(0, 1, 40)]
    tag, _ = fit_tag(rows, [r["x"] > 0.5 for r in rows], ("x",))
    ConditionModel({"missing:pinion": tag}, record={"episodes": 40}).save(tmp_path / "m.json")
    again = ConditionModel.load(tmp_path / "m.json")
    assert again.tags["missing:pinion"] == tag and again.record == {"episodes": 40}
    (tmp_path / "bad.json").write_text(json.dumps({"tags": {"x": {"features": 1}}}))
    with pytest.raises(ValueError, match="not a condition model"):
        ConditionModel.load(tmp_path / "bad.json")


def test_a_nudge_along_the_axis_only_follows_an_end_cap_set_further_back():
    """The end cap slides along the motor's axis only: a member whose end cap ends 5 mm further
    back is followed by 5 mm along the axis, and a sideways offset of the cloud is not taken (it
    is the alignment's to fit); without the restriction the nudge takes both."""
    from scipy.spatial import cKDTree

    from agents.inspection.evidence import _nudge

    rng = np.random.default_rng(3)
    disc = rng.uniform(-0.02, 0.02, size=(400, 3)) * np.array([0.1, 1.0, 1.0])  # a 4 mm slab
    axis = np.array([1.0, 0.0, 0.0])
    offset = np.array([-0.005, 0.002, 0.0])  # 5 mm back along the axis, 2 mm sideways
    tree = cKDTree(disc + offset)
    along = _nudge(disc, tree, 0.008, only_axis=axis)
    assert along[0] == pytest.approx(-0.005, abs=5e-4)
    assert np.allclose(along[1:], 0.0, atol=1e-12)
    free = _nudge(disc, tree, 0.008)
    assert free[1] == pytest.approx(0.002, abs=5e-4)



def test_a_part_said_to_miss_its_solenoid_misses_its_terminals_too():
    """The terminals are the solenoid cap's studs: with the solenoid said missing they are
    ``missing`` too, even when their own evidence says nothing or no view looked at them; with
    the solenoid present their own evidence decides."""
    from agents.inspection.condition import decide_states
    from agents.inspection.condition_model import TagModel
    from motorgen.spec import COMPONENTS

    solenoid = TagModel(("solenoid.near",), (0.5,), (0.1,), (-5.0,), 0.0, 0.9)
    never = TagModel(("terminals.near",), (0.5,), (0.1,), (-5.0,), 0.0, 1.0)
    model = ConditionModel({"missing:solenoid": solenoid, "missing:terminals": never})
    values = {f"{c}.{f}": 1.0 for c in COMPONENTS for f in ("looked", "near")}
    values.update({"residual_mm": 1.5, "terminals.near": 0.0, "terminals.looked": 0.05})
    tags, states, _ = decide_states({**values, "solenoid.near": 0.0}, model)
    assert tags == ["missing:solenoid", "missing:terminals"]
    assert states["terminals"] == ("missing", states["solenoid"][1])
    tags, states, _ = decide_states(values, model)
    assert tags == [] and states["solenoid"][0] == "present"
    assert states["terminals"][0] == "unseen"  # looked at on 5 % of its surface
