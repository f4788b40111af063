import json

import numpy as np
import pytest
import torch

from agents.env import make_env
from agents.policies.candidates import CandidateViews
from agents.policies.scorer import ScorerConfig, ScorerNet, ScorerPlanner, load_scorer
from agents.scorer_labels import LabelConfig, label_dataset
from agents.train_scorer import load_labels, main, regret, turned

TINY = ScorerConfig(n_points=64, stage1=(8, 16), stage2=(32, 32), head=(64,))


@pytest.fixture(scope="module")
def label_dir(motor_dir, tmp_path_factory):
    out = tmp_path_factory.mktemp("labels")
    env = {"motors": str(motor_dir), "split": "all", "n_samples": 800, "n_points": 64,
           "placement": "random"}  # fmt: skip
    assert label_dataset(LabelConfig(env=env), out, episodes=1) == 6
    return out


def test_turning_a_batch_turns_the_cloud_about_the_table_axis_and_rolls_the_labels():
    cand = CandidateViews()
    k = len(cand)
    rng = np.random.default_rng(0)
    batch = tuple(torch.as_tensor(a, dtype=torch.float32) for a in (
        rng.normal(size=(2, 5, 3)), rng.random((2, 2)), rng.random((2, k)),
        rng.random((2, k)) > 0.5, rng.random((2, k))))  # fmt: skip
    cloud, progress, gain, reachable, togo = turned(batch, torch.tensor([0, 3]), cand)
    assert torch.equal(reachable[0], batch[3][0]) and torch.equal(togo[0], batch[4][0])
    assert torch.allclose(cloud[0], batch[0][0]) and torch.equal(gain[0], batch[2][0])
    # three table steps of 30 deg: a quarter turn about z, heights kept
    x, y, z = batch[0][1].T
    assert torch.allclose(cloud[1], torch.stack([-y, x, z], dim=1), atol=1e-6)
    expected = cand.roll_turns(batch[2][1].numpy(), 3)
    assert np.allclose(gain[1].numpy(), expected)
    assert torch.equal(progress, batch[1])


def test_a_scorer_trains_on_labels_saves_tensors_only_and_loads(label_dir, tmp_path, capsys):
    from agents import train_scorer

    path = train_scorer.train_scorer(label_dir, tmp_path, TINY, epochs=3, threads=1)
    assert path == tmp_path / "scorer.pt"
    net, record = load_scorer(path)  # torch.load(weights_only=True): no pickled code
    assert record["config"]["n_points"] == 64 and record["train_states"] > 0
    assert (tmp_path / "progress.csv").read_text().count("\n") == 4
    _, val_set = load_labels(label_dir)
    lost, best_share = regret(net, val_set)
    assert lost >= 0.0 and 0.0 <= best_share <= 1.0


def test_an_untrained_scorer_still_only_picks_views_the_cell_reaches(motor_dir):
    env = make_env(motors=str(motor_dir), split="all", n_points=64, n_samples=800).unwrapped
    planner = ScorerPlanner(ScorerNet(TINY))
    obs, info = env.reset(seed=1, options={"motor_index": 0})
    planner.begin_episode(env, 1)
    for _ in range(3):
        obs, _, terminated, truncated, info = env.step(planner.act(obs, info))
        assert info["reachable"], info["reason"]
        if terminated or truncated:
            break


def test_vpp_train_scorer_exits_2_on_a_missing_label_folder(tmp_path, capsys):
    with pytest.raises(SystemExit) as exc:
        main(["--labels", str(tmp_path / "none"), "--out", str(tmp_path / "run")])
    assert exc.value.code == 2
    assert "--labels" in capsys.readouterr().err


def test_labels_of_two_cloud_sizes_or_of_another_n_points_are_refused(label_dir, tmp_path):
    """Shards labelled with another --n-points cannot be stacked into one set (found with
    real data: 512- and 256-row shards in one folder), nor train a scorer of other rows."""
    import shutil

    from agents import train_scorer

    with pytest.raises(train_scorer.LabelSetError, match="64 rows, the scorer's n_points is 256"):
        train_scorer.train_scorer(label_dir, tmp_path / "run", ScorerConfig(), epochs=1)
    mixed = tmp_path / "mixed"
    shutil.copytree(label_dir, mixed)
    first = sorted(mixed.glob("*.npz"))[0]
    with np.load(first) as shard:
        arrays = dict(shard)
    arrays["cloud"] = np.concatenate([arrays["cloud"]] * 2, axis=1)
    np.savez(first, **arrays)
    with pytest.raises(train_scorer.LabelSetError, match=r"\[64, 128\] rows"):
        load_labels(mixed)


def test_the_returns_suite_takes_a_scorer_file_as_an_agent(label_dir, tmp_path, monkeypatch):
    """Also with two conditions at once, in worker processes. (`vpp-eval --suite ... --jobs 2`
    with a scorer hung once in torch's load_state_dict in a forked worker, the parent having run
    torch on two threads; workers now start by forkserver. This test does not reproduce that
    hang: here torch runs on one thread and fork passes too.)"""
    from agents import train_scorer
    from agents.evaluate import main as vpp_eval

    monkeypatch.setenv("MOTORVPP_CACHE", str(tmp_path / "cache"))
    path = train_scorer.train_scorer(label_dir, tmp_path / "run", TINY, epochs=1, threads=1)
    out = tmp_path / "suite"
    argv = ["--suite", "returns", "--conditions", "nominal,turned", "--jobs", "2",
            "--agent", str(path), "--episodes", "1", "--out", str(out)]  # fmt: skip
    assert vpp_eval(argv) == 0
    report = json.loads((out / "suite.json").read_text())
    assert [r["agent"] for r in report["summary"]] == ["scorer"] * 3


def test_the_listwise_term_is_lowest_for_the_labelled_order_and_ignores_unreachable_views():
    from agents.policies.scorer import GAIN_SCALE
    from agents.train_scorer import listwise_loss

    rng = np.random.default_rng(1)
    gain = torch.as_tensor(rng.uniform(0, 20, (4, 30)), dtype=torch.float32)
    gain[3] *= 0.05  # an end-game state: gains of a point or less
    reachable = torch.as_tensor(rng.random((4, 30)) < 0.7)
    reachable[2] = False  # nothing reachable: ranks nothing
    exact = listwise_loss(gain / GAIN_SCALE, gain, reachable)
    reversed_order = listwise_loss(-gain / GAIN_SCALE, gain, reachable)  # cross-entropy >= entropy
    noisy = listwise_loss((gain + torch.randn_like(gain)) / GAIN_SCALE, gain, reachable)
    assert torch.isfinite(exact) and exact < noisy and exact < reversed_order
    moved = (gain / GAIN_SCALE).clone()
    moved[~reachable] = 1e3  # predictions for views the cell cannot take do not count
    assert torch.allclose(listwise_loss(moved, gain, reachable), exact)
