import pytest

from agents.env.rewards import REWARDS, RewardInput


def test_dense_reward_is_the_share_of_the_uncovered_surface_gained():
    # 40 % covered, the scan adds 15 points of 60 still uncovered: 0.25
    assert REWARDS["dense"](RewardInput(40.0, 55.0, 2, False, 90.0)) == pytest.approx(0.25)
    # the first scan: the share of the whole surface
    assert REWARDS["dense"](RewardInput(0.0, 37.0, 1, False, 90.0)) == pytest.approx(0.37)


def test_dense_reward_is_zero_for_a_step_without_new_surface():
    assert REWARDS["dense"](RewardInput(50.0, 50.0, 3, False, 90.0)) == 0.0


def test_sparse_reward_pays_coverage_per_scan_only_at_a_successful_end():
    assert REWARDS["sparse"](RewardInput(85.0, 92.0, 4, True, 90.0)) == pytest.approx(23.0)
    assert REWARDS["sparse"](RewardInput(50.0, 70.0, 2, False, 90.0)) == 0.0


def test_sparse_reward_is_minus_one_for_a_failed_episode():
    assert REWARDS["sparse"](RewardInput(80.0, 85.0, 10, True, 90.0)) == -1.0
