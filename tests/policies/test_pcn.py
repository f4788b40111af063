import gymnasium as gym
import numpy as np
import pytest
import torch

from agents.policies import PCNExtractor


def _extractor(n_points: int = 64) -> PCNExtractor:
    torch.manual_seed(0)
    return PCNExtractor(gym.spaces.Box(-2, 2, (n_points, 3), np.float32), (16, 32), (48, 40))


def test_pcn_features_have_the_width_of_the_last_stage():
    features = _extractor()(torch.randn(5, 64, 3))
    assert features.shape == (5, 40)
    assert _extractor().features_dim == 40


def test_pcn_features_do_not_depend_on_the_order_of_the_points():
    extractor = _extractor()
    cloud = torch.randn(3, 64, 3)
    shuffled = cloud[:, torch.randperm(64)]
    torch.testing.assert_close(extractor(cloud), extractor(shuffled))


def test_pcn_features_change_when_the_cloud_changes():
    extractor = _extractor()
    cloud = torch.randn(1, 64, 3)
    assert not torch.allclose(extractor(cloud), extractor(cloud * 1.5))


def test_pcn_global_feature_is_concatenated_back_onto_each_point():
    extractor = _extractor()
    assert extractor.stage2[0].in_features == 2 * extractor.stage1[-1].out_features


def test_pcn_rejects_observations_that_are_not_point_clouds():
    with pytest.raises(ValueError, match=r"\(N, 3\)"):
        PCNExtractor(gym.spaces.Box(-1, 1, (64, 4), np.float32))


def test_pcn_appends_the_progress_vector_of_a_dict_observation():
    from agents.env.observation import observation_space

    torch.manual_seed(0)
    extractor = PCNExtractor(observation_space(32), (8, 16), (24, 20))
    obs = {"cloud": torch.randn(2, 32, 3), "progress": torch.tensor([[0.1, 0.1], [0.5, 0.3]])}
    features = extractor(obs)
    assert features.shape == (2, 22) and extractor.features_dim == 22
    torch.testing.assert_close(features[:, 20:], obs["progress"])
