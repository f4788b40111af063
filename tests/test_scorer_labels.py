import numpy as np
import pytest

from agents.env import make_env
from agents.env.placement import Placement
from agents.scanner.reachable import greedy_cover
from agents.scorer_labels import LabelConfig, _label_task, greedy_views_to_goal, label_episode


def test_greedy_views_to_goal_counts_what_greedy_set_cover_picks():
    rng = np.random.default_rng(3)
    for _ in range(20):
        masks = rng.random((30, 200)) < 0.15
        covered = rng.random(200) < 0.2
        goal = float(rng.integers(60, 190))
        picks = greedy_cover(masks, covered, goal, 10)
        reached = np.count_nonzero(covered | masks[picks].any(axis=0)) >= goal if picks else (
            np.count_nonzero(covered) >= goal)  # fmt: skip
        expected = len(picks) if reached else 11
        assert greedy_views_to_goal(masks, covered, goal, 10) == expected


@pytest.fixture(scope="module")
def label_env(motor_dir):
    return make_env(motors=str(motor_dir), split="all", n_samples=1500, plan_paths=False).unwrapped


def test_a_labelled_gain_is_what_the_environment_then_measures(label_env):
    """The label of the greedy pick equals the coverage the environment adds when it is taken."""
    config = LabelConfig(epsilon=0.0)
    arrays = label_episode(label_env, 0, seed=4, config=config, repeats=1)
    gains = arrays["gain"]
    assert gains.shape[1] == len(config.candidates) == 360
    # replay the same greedy episode through the environment and compare step by step
    obs, info = label_env.reset(seed=4, options={"motor_index": 0})
    from agents.scorer_labels import _Oracle

    oracle = _Oracle(label_env, config.candidates)
    for row in range(len(gains)):
        views, _, reachable = oracle.state()
        pick = int(np.argmax(np.where(reachable, gains[row], -1.0)))
        obs, _, terminated, truncated, info = label_env.step(label_env.action_for(views[pick]))
        assert info["new_coverage"] == pytest.approx(gains[row][pick], abs=1e-3)
        if row + 1 < len(gains):
            assert np.array_equal(obs["cloud"].astype(np.float16), arrays["cloud"][row + 1])
    assert terminated or truncated
    assert np.nanmin(arrays["togo"][0]) >= 1  # nothing reaches the goal before the first scan


def test_labels_are_the_same_bytes_for_the_same_part_clamping_and_seed(motor_dir):
    env = {"motors": str(motor_dir), "split": "all", "n_samples": 1000, "placement": "random"}
    config = LabelConfig(env=env)
    name_a, bytes_a = _label_task(config, 1, 9)
    name_b, bytes_b = _label_task(config, 1, 9)
    assert name_a == name_b == "motor_0001_s9.npz"
    assert bytes_a == bytes_b


def test_turning_the_part_on_the_table_rolls_the_labels_by_the_same_table_steps(label_env):
    """A part (and its jaws) turned by one table step shows candidate j what j + 1 showed before:
    the symmetry the scorer's training augmentation uses."""
    config = LabelConfig(epsilon=0.0)
    cand = config.candidates
    labels = []
    for yaw in (0.0, cand.turn_step_deg):
        label_env.reset(seed=0, options={"motor_index": 2, "placement": Placement(yaw_deg=yaw)})
        from agents.scorer_labels import _Oracle

        _, masks, _ = _Oracle(label_env, cand).state()
        labels.append(masks.sum(axis=1).astype(float))
    rolled = cand.roll_turns(labels[0], 1)
    assert np.corrcoef(rolled, labels[1])[0, 1] > 0.98
    assert np.corrcoef(labels[0], labels[1])[0, 1] < np.corrcoef(rolled, labels[1])[0, 1]


def test_a_scorer_driven_episode_takes_the_scorers_best_reachable_pick(label_env):
    """DAgger labels: the states follow the scorer's own picks, each labelled by the oracle."""
    import torch

    from agents.policies.scorer import ScorerConfig, ScorerNet
    from agents.scorer_labels import _Oracle

    torch.manual_seed(0)
    net = ScorerNet(ScorerConfig(n_points=label_env.config.n_points, stage1=(8, 16),
                                 stage2=(32, 32), head=(32,), score="gain")).eval()  # fmt: skip
    config = LabelConfig(epsilon=0.0)
    arrays = label_episode(label_env, 0, seed=4, config=config, repeats=1, scorer=net)
    greedy = label_episode(label_env, 0, seed=4, config=config, repeats=1)
    assert not np.array_equal(arrays["gain"][1:2], greedy["gain"][1:2])
    obs, info = label_env.reset(seed=4, options={"motor_index": 0})
    oracle = _Oracle(label_env, config.candidates)
    for row in range(len(arrays["gain"]) - 1):
        views, _, reachable = oracle.state()
        options = np.flatnonzero(reachable)
        pick = int(options[np.argmax(net.scores(obs)[options])])
        obs, _, _, _, info = label_env.step(label_env.action_for(views[pick]))
        assert info["new_coverage"] == pytest.approx(arrays["gain"][row][pick], abs=1e-3)
        assert np.array_equal(obs["cloud"].astype(np.float16), arrays["cloud"][row + 1])


@pytest.mark.parametrize("case", ["missing", "corrupt", "wrong size"])
def test_vpp_label_refuses_a_planner_that_is_not_a_scorer_for_its_clouds(
    case, motor_dir, tmp_path, capsys
):
    from agents.policies.scorer import ScorerConfig, ScorerNet, save_scorer
    from agents.scorer_labels import main

    planner = tmp_path / "scorer.pt"
    if case == "corrupt":  # not torch's format: its error is many lines long
        planner.write_bytes(b"x")
        planner.with_suffix(".json").write_text('{"config": {"n_points": 256}}')
    if case == "wrong size":  # a real scorer, trained for 64-point clouds
        save_scorer(ScorerNet(ScorerConfig(n_points=64, stage1=(8,), stage2=(8,), head=(8,))),
                    planner, {})  # fmt: skip
    argv = ["--motors", str(motor_dir), "--out", str(tmp_path / "labels"), "--planner",
            str(planner), "--n-points", "256"]  # fmt: skip
    with pytest.raises(SystemExit) as exc:
        main(argv)
    assert exc.value.code == 2
    lines = capsys.readouterr().err.strip().splitlines()
    assert not any(line.startswith("Traceback") for line in lines)
    err = lines[-1]
    assert "--planner" in err and (
        "64-point" in err if case == "wrong size" else "not a scorer" in err
    )
    assert not (tmp_path / "labels").exists()  # refused before anything is written
