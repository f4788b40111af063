"""The condition report on real scans: a part without its solenoid is told from the same part
intact after the default planner's own stop, and a component no view took is ``unseen``."""

from __future__ import annotations

import numpy as np
import pytest

import motorgen
from agents.env import make_env
from agents.evaluation.condition_samples import true_seen_fractions
from agents.evaluation.episode import run_episode
from agents.evaluation.planners import make_planner, stop_env_kwargs
from agents.inspection import ConditionEstimator
from motorgen.conditions import Missing


@pytest.fixture(scope="module")
def parts(tmp_path_factory):
    """One held-out motor, intact and without its solenoid (and so its terminals), as a folder of
    STLs with each part's face labels beside it."""
    seed = next(s for s in (motorgen.motor_seed(9090, i) for i in range(50)) if s % 5 == 0)
    params = motorgen.sample(seed)
    out = tmp_path_factory.mktemp("parts")
    gone = motorgen.Variant(defects=(Missing("solenoid"), Missing("terminals")))
    for name, variant in (("intact", motorgen.INTACT), ("no_solenoid", gone)):
        motor = motorgen.build_motor(params, variant)
        motor.mesh.export(out / f"{name}.stl")
        np.save(out / f"{name}.labels.npy", motor.labels)
    return out


@pytest.fixture(scope="module")
def estimator():
    return ConditionEstimator.default()


@pytest.fixture(scope="module")
def played(parts, estimator):
    """Each part after the default planner's own stop: (its report, its evidence)."""
    out = {}
    for index, name in enumerate(p.stem for p in sorted(parts.glob("*.stl"))):
        planner = make_planner("shape_prior", "estimate")
        env = make_env(motors=str(parts), split="all", **stop_env_kwargs("estimate"))
        run_episode(env, planner, seed=0, motor_index=index)
        u = env.unwrapped
        per_reference, values = estimator.evidence(u.cloud(), u.T_object_scans)
        out[name] = (estimator.decide(per_reference, values, u.scans), values)
        env.close()
    return out


def test_the_evidence_tells_a_missing_solenoid_from_the_intact_part(played):
    (intact, intact_values), (gone, gone_values) = played["intact"], played["no_solenoid"]
    assert intact.reference["reliable"] and gone.reference["reliable"]
    # where the family has a solenoid, the intact part's cloud is there and the other's is not
    assert intact_values["solenoid.near"] > 0.9 > 0.4 > gone_values["solenoid.near"]
    p_intact, p_gone = (r.probabilities["missing:solenoid"] for r in (intact, gone))
    assert p_gone > 10 * p_intact
    # the intact part is said intact: nothing missing, its solenoid present
    assert intact.states()["solenoid"] == "present"
    assert not any(t.startswith("missing:") for t in intact.tags), intact.tags


@pytest.mark.xfail(strict=True, reason="issue 34: missing:solenoid is said on 3 of the 6 held-out "
                   "parts without one (docs/results.md); this part is one it misses")  # fmt: skip
def test_the_report_says_the_solenoid_is_missing(played):
    gone, _ = played["no_solenoid"]
    assert gone.states()["solenoid"] == "missing" and "missing:solenoid" in gone.tags


def test_a_component_no_view_took_is_unseen(parts, estimator):
    env = make_env(motors=str(parts), split="all")
    u = env.unwrapped
    env.reset(seed=0, options={"motor_index": 0})
    from agents.env.actions import View

    # one low view from the drive end's side: the commutator end and the far side are behind it
    view = View(phi_deg=45.0, theta_deg=67.5, r_m=0.5, turntable_deg=0.0)
    env.step(u.action_for(view))
    assert u.scans == 1
    truth = true_seen_fractions(u, parts / "intact.labels.npy")
    hidden = [c for c, share in truth.items() if share == 0.0 and c != "attachment"]
    assert hidden, f"the test view saw every component: {truth}"
    report = estimator.report(u.cloud(), u.T_object_scans)
    states = report.states()
    for component in hidden:
        assert states[component] == "unseen", (component, report.as_dict()["components"])
    said = {t.split(":")[1] for t in report.tags if ":" in t}
    assert not said & set(hidden)
    env.close()
