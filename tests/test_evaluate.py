import json

import numpy as np
import pytest

from agents.evaluation.cli import main
from agents.evaluation.cycle_time import CycleTimeModel


def test_vpp_eval_writes_the_table_json_and_plot_for_each_agent(motor_dir, tmp_path, capsys):
    out = tmp_path / "eval"
    argv = ["--agent", "heuristic", "--agent", "random", "--motors", str(motor_dir),
            "--split", "all", "--episodes", "2", "--out", str(out)]  # fmt: skip
    assert main(argv) == 0
    report = json.loads((out / "eval.json").read_text())
    assert [row["agent"] for row in report["summary"]] == ["heuristic", "random"]
    assert len(report["episodes"]) == 4
    heuristic = [e for e in report["episodes"] if e["agent"] == "heuristic"]
    assert all(e["scans"] == 6 and len(e["coverage_per_step"]) == 7 for e in heuristic)
    assert all(e["coverage_surface"] < e["coverage"] for e in heuristic)
    assert (out / "coverage_vs_scans.png").stat().st_size > 10_000
    assert (out / "scans_needed.png").stat().st_size > 10_000
    assert "| heuristic |" in (out / "eval.md").read_text()
    assert "| random |" in capsys.readouterr().out


def test_vpp_eval_with_a_condition_report_scores_it_against_the_manifests(motor_dir, tmp_path):
    """motor_dir's parts are intact: every episode gets a report, the manifests' tags beside it,
    and the summary counts each tag's parts and reports (here: none of either, and no false
    alarm from a reliable fit)."""
    out = tmp_path / "eval"
    argv = ["--agent", "shape_prior", "--stop", "estimate", "--condition-report", "--motors",
            str(motor_dir), "--split", "all", "--episodes", "1", "--out", str(out)]  # fmt: skip
    assert main(argv) == 0
    report = json.loads((out / "eval.json").read_text())
    (episode,) = report["episodes"]
    assert episode["true_tags"] == [] and episode["condition_tags"] == []  # no false alarm
    assert set(episode["condition_states"]) == {
        "housing", "end_cap", "flange", "nose", "pinion", "solenoid", "terminals",
        "through_bolts", "ear"}  # fmt: skip
    metrics = report["summary"][0]["condition"]
    assert all(m["parts"] == 0 for m in metrics.values())
    assert sum(m["said"] for m in metrics.values()) == len(episode["condition_tags"])
    assert "| agent | tag | parts | said | precision | recall |" in (out / "eval.md").read_text()


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--agent", "oracle"], "--agent"),
        (["--agent", "random", "--episodes", "0"], "--episodes"),
        (["--agent", "random", "--motors", "/nonexistent"], "--motors"),
        (["--agent", "random", "--stop", "estimate@0.3"], "--stop estimate@0.3"),
        (["--agent", "random", "--stop", "fixed@0.9"], "--stop fixed@0.9"),
        (["--agent", "random", "--stop", "estimate@x"], "--stop estimate@x"),
    ],
)
def test_vpp_eval_rejects_bad_arguments_with_exit_code_2(argv, message, capsys):
    with pytest.raises(SystemExit) as exc:
        main(argv)
    assert exc.value.code == 2
    assert message in capsys.readouterr().err


def test_the_returns_suite_writes_its_table_and_plot(tmp_path, monkeypatch, capsys):
    monkeypatch.setenv("MOTORVPP_CACHE", str(tmp_path / "cache"))
    out = tmp_path / "suite"
    argv = ["--suite", "returns", "--conditions", "nominal,small", "--agent", "heuristic",
            "--agent", "random", "--episodes", "1", "--out", str(out)]  # fmt: skip
    assert main(argv) == 0
    report = json.loads((out / "suite.json").read_text())
    rows = [(r["condition"], r["agent"]) for r in report["summary"]]
    assert rows == [
        ("nominal", "heuristic"), ("nominal", "random"), ("small", "heuristic"),
        ("small", "random"), ("**all**", "heuristic"), ("**all**", "random"),
    ]  # fmt: skip
    # the heuristic's cycle: its timed arm motion, five 60 deg turns and six acquisitions
    heuristic = report["episodes"]["nominal"][0]
    cycle = CycleTimeModel.load()
    expected = (heuristic["path_duration_s"] + 300.0 / cycle.turntable_speed_deg_s
                + 6 * cycle.acquisition_time_s)  # fmt: skip
    assert report["summary"][0]["cycle_s"].startswith(f"{expected:.1f} ")
    assert heuristic["scans"] == 6 and heuristic["placement"]["pose"] == "side"
    assert (out / "suite_scans.png").stat().st_size > 10_000
    assert "| small | random |" in capsys.readouterr().out


@pytest.mark.parametrize("name", ["nominal", "small", "large", "damaged", "other-family", "mixed"])
def test_each_conditions_parts_carry_its_motorgen_options_in_the_manifest(name, tmp_path):
    from agents.env.conditions import CONDITIONS, condition_motors
    from agents.env.motors import MotorSet
    from motorgen.export import read_manifest

    options = CONDITIONS[name].parts
    out = condition_motors(options, 2, root=tmp_path)
    parts = MotorSet(out, "heldout")
    records = read_manifest(out)
    assert len(parts) == 2 and len(records) > 2  # the train motors before them come along
    families = {"mixed": {"classic", "offset"}}.get(options.family, {options.family})
    low, high = options.scale or (1.0, 1.0)
    for index, entry in enumerate(parts.entries):
        record = records[entry.motor_id]
        if name == "nominal":  # motorgen's default run: no variant fields, as before variants
            assert {"family", "scale", "condition"}.isdisjoint(record)
        else:
            assert record["family"] in families and low <= record["scale"] <= high
            assert isinstance(record["condition"], list)
            if options.condition == "new":
                assert record["condition"] == []
        mesh = parts.mesh(index)
        assert mesh.is_watertight and mesh.body_count == 1, (name, entry.motor_id)
    # asked again for more, the dataset grows and keeps its first parts
    assert condition_motors(options, 3, root=tmp_path) == out
    assert MotorSet(out, "heldout").entries[:2] == parts.entries


def test_damaged_parts_are_motorgens_returns_and_other_family_its_offset_starters(tmp_path):
    from agents.env.conditions import CONDITIONS, condition_motors
    from motorgen.conditions import DEFECT_TABLE
    from motorgen.export import read_manifest

    damaged = read_manifest(condition_motors(CONDITIONS["damaged"].parts, 4, root=tmp_path))
    assert any(r["condition"] for r in damaged.values())  # ~85 % of returns carry a defect
    tags = {tag for r in damaged.values() for tag in r["condition"]}
    assert tags <= {spec.tag for spec in DEFECT_TABLE}, tags
    offset = read_manifest(condition_motors(CONDITIONS["other-family"].parts, 1, root=tmp_path))
    assert {r["family"] for r in offset.values()} == {"offset"}


def test_small_parts_are_the_generated_motors_scaled_as_a_whole(tmp_path):
    import trimesh

    import motorgen
    from agents.env.conditions import CONDITIONS, condition_motors
    from agents.env.motors import MotorSet
    from motorgen.export import read_manifest

    out = condition_motors(CONDITIONS["small"].parts, 1, root=tmp_path)
    entry = MotorSet(out, "heldout").entries[0]
    record = read_manifest(out)[entry.motor_id]
    assert 0.70 <= record["scale"] <= 0.85
    written = trimesh.load_mesh(entry.path)
    generated = motorgen.build(motorgen.sample(record["seed"]))
    np.testing.assert_allclose(written.extents, record["scale"] * generated.extents, rtol=1e-3)


def test_the_fixed_sequence_is_planned_on_the_widest_training_distribution():
    from agents.env.conditions import CONDITIONS, FIXED_TRAINING
    from agents.env.placement import PLACEMENTS

    assert FIXED_TRAINING.parts == CONDITIONS["mixed"].parts
    assert (FIXED_TRAINING.parts.condition, FIXED_TRAINING.parts.family) == ("returns", "mixed")
    assert FIXED_TRAINING.placement == PLACEMENTS["random"]


def test_the_suite_refuses_motors_and_an_unknown_condition(tmp_path, capsys):
    for argv, message in [
        (["--motors", str(tmp_path)], "--motors"),
        (["--conditions", "nominal,dented"], "dented"),
    ]:
        with pytest.raises(SystemExit) as exc:
            main(["--suite", "returns", "--agent", "heuristic", "--out", str(tmp_path), *argv])
        assert exc.value.code == 2
        assert message in capsys.readouterr().err


def test_table_turns_take_the_short_way_at_the_assumed_speed():
    cycle = CycleTimeModel(turntable_speed_deg_s=60.0, acquisition_time_s=0.5)
    assert cycle.turn_time_s([0.0, 350.0, 350.0, 170.0]) == pytest.approx((10 + 0 + 180) / 60)
    assert cycle.cycle_time_s(2.0, [0.0, 90.0], 3) == pytest.approx(2.0 + 1.5 + 1.5)
    with pytest.raises(ValueError, match="turntable_speed"):
        CycleTimeModel(0.0, 0.5)


def test_the_suite_runs_the_default_planner_and_every_shipped_policy_when_none_is_named():
    from agents.evaluation.suite import BASELINES, default_agents
    from agents.planning import DEFAULT_POLICY, POLICY_DIR

    agents = default_agents()
    assert DEFAULT_POLICY in agents and set(BASELINES) <= set(agents)
    assert {str(p) for p in POLICY_DIR.glob("*.zip")} <= set(agents)


def test_a_stop_at_another_confidence_scales_the_bound_and_names_its_rows():
    from agents.evaluation.planners import default_estimator, make_planner
    from agents.evaluation.stopping import StoppingPlanner, parse_stop
    from agents.inspection.coverage import EstimateFeatures

    assert parse_stop("estimate@0.95") == ("estimate", 0.95) and parse_stop("fixed") == (
        "fixed", None)  # fmt: skip
    estimator = default_estimator()
    bold = StoppingPlanner(make_planner("random"), "estimate@0.9", estimator)
    usual = StoppingPlanner(make_planner("random"), "estimate", estimator)
    assert bold.name == "random [estimate@0.9]" and bold.stop == "estimate"
    assert bold.estimator.stop.confidence == 0.9 and usual.estimator.stop.confidence == 0.98
    features = EstimateFeatures(raw_pct=80.0, spread_pct=2.0, fit_mm=5.0, scans=5)
    estimate, low_bold = (p.estimator.from_features(features) for p in (usual, bold))
    assert low_bold.stop_low_pct > estimate.stop_low_pct  # a bolder bound: closer to the value
