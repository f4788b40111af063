import pickle

import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env as gym_check_env
from stable_baselines3.common.env_checker import check_env as sb3_check_env

from agents.env import InspectEnv, View


def _reachable_action(env, deg=0.0):
    u = env.unwrapped
    return u.mapper.to_action(View(90.0, 45.0, 0.6, deg), u.ranges)


def _unreachable_action(env):
    """A corner of the action box the arm cannot take (searched, not assumed)."""
    u = env.unwrapped
    for phi in (45.0, 135.5):
        for theta in (22.5, 67.5):
            view = View(phi, theta, u.ranges.r_m[1], 0.0)
            if not u.cell.reach(u.T_base_camera(view), 0.0, u.q).ok:
                return u.mapper.to_action(view, u.ranges)
    pytest.fail("every corner of the action box is reachable: the test needs an unreachable one")


def test_raw_env_passes_the_gymnasium_and_sb3_checkers_without_any_wrapper(motor_dir):
    env = InspectEnv(motors=str(motor_dir), split="all", n_samples=4000)
    gym_check_env(env, skip_render_check=True)
    sb3_check_env(env, warn=True)


def test_first_observation_is_the_empty_cloud_and_later_ones_stay_in_bounds(make):
    env = make()
    obs, info = env.reset(seed=1)
    assert obs["cloud"].shape == (256, 3) and not obs["cloud"].any()
    np.testing.assert_array_equal(obs["progress"], [0.0, 0.0])
    assert info["coverage"] == 0.0 and info["scans"] == 0
    obs, *_, info = env.step(_reachable_action(env))
    assert info["reachable"] and info["scans"] == 1 and info["coverage"] > 0
    cloud = obs["cloud"]
    assert np.abs(cloud).max() <= 2.0 and cloud.std(axis=0).min() > 0.01
    np.testing.assert_allclose(obs["progress"], [0.1, 0.1])


def test_same_seed_gives_the_same_episode(make):
    def episode(env):
        obs, _ = env.reset(seed=7)
        out = [*obs.values()]
        rng = np.random.default_rng(0)
        for _ in range(4):
            obs, reward, *_, info = env.step(rng.uniform(-1, 1, 4).astype(np.float32))
            out += [*obs.values(), np.array([reward, info["coverage"]])]
        return out

    for a, b in zip(episode(make()), episode(make()), strict=True):
        np.testing.assert_array_equal(a, b)


def test_dense_reward_follows_the_formula_on_the_coverage_history(make):
    env = make(reward="dense", goal_pct=100.0)
    _, info = env.reset(seed=3)
    for deg in (0.0, 120.0, 240.0):
        psi_prev = info["coverage"]
        _, reward, *_, info = env.step(_reachable_action(env, deg))
        assert reward == pytest.approx((info["coverage"] - psi_prev) / (100.0 - psi_prev))


def test_sparse_reward_is_minus_one_at_truncation_and_zero_before(make):
    env = make(reward="sparse", goal_pct=100.0, max_steps=2)
    env.reset(seed=3)
    _, r1, term1, trunc1, _ = env.step(_reachable_action(env))
    _, r2, term2, trunc2, _ = env.step(_reachable_action(env, 180.0))
    assert (r1, term1, trunc1) == (0.0, False, False)
    assert (r2, term2, trunc2) == (-1.0, False, True)


def test_reaching_the_goal_terminates_and_pays_coverage_per_scan(make):
    env = make(reward="sparse", goal_pct=5.0)
    env.reset(seed=3)
    _, reward, terminated, truncated, info = env.step(_reachable_action(env))
    assert terminated and not truncated
    assert reward == pytest.approx(info["coverage"] / 1)


def test_episode_is_truncated_after_max_steps(make):
    env = make(goal_pct=100.0, max_steps=3)
    env.reset(seed=0)
    flags = [env.step(_reachable_action(env, 90.0 * k))[2:4] for k in range(3)]
    assert flags == [(False, False), (False, False), (False, True)]


def test_unreachable_pick_takes_no_scan_but_counts_as_a_step_in_the_state(make):
    env = make()
    obs0, _ = env.reset(seed=2)
    obs, reward, _terminated, _truncated, info = env.step(_unreachable_action(env))
    assert not info["reachable"] and info["reason"] != "ok"
    assert (info["scans"], info["steps"], info["unreachable"]) == (0, 1, 1)
    assert reward == 0.0 and info["coverage"] == 0.0
    np.testing.assert_array_equal(obs["cloud"], obs0["cloud"])
    np.testing.assert_allclose(obs["progress"], [0.1, 0.0])  # the state still changes


def test_env_pickles_mid_episode_and_continues_identically(make):
    env = make().unwrapped
    env.reset(seed=5)
    env.step(_reachable_action(env))
    clone = pickle.loads(pickle.dumps(env))
    assert isinstance(clone, InspectEnv)
    a = env.step(_reachable_action(env, 200.0))
    b = clone.step(_reachable_action(clone, 200.0))
    np.testing.assert_array_equal(a[0]["cloud"], b[0]["cloud"])
    assert a[1:4] == b[1:4] and a[4]["coverage"] == b[4]["coverage"]


def test_planned_moves_report_a_collision_free_timed_path(make):
    env = make(plan_paths=True, action_type="3t3r")
    env.reset(seed=4)
    u = env.unwrapped
    _, _, _, _, info = env.step(
        u.mapper.to_action(View(90.0, 45.0, 0.6, 30.0, 5.0, -5.0), u.ranges)
    )
    assert info["reachable"], info["reason"]
    assert info["path_duration_s"] > 0 and info["path_length_rad"] > 0
    np.testing.assert_allclose(
        u.cell.fk(info["q"]), u.T_base_camera(View(90, 45, 0.6, 30, 5, -5)), atol=1e-6
    )


def test_bad_arguments_name_the_argument(motor_dir):
    with pytest.raises(ValueError, match="action_type"):
        InspectEnv(motors=str(motor_dir), action_type="2t2r")
    with pytest.raises(ValueError, match="goal_pct"):
        InspectEnv(motors=str(motor_dir), goal_pct=120.0)


def test_coverable_basis_measures_psi_against_a_ceiling_below_the_whole_surface(make):
    env = make(goal_pct=100.0)
    _, info = env.reset(seed=0)
    assert 50.0 < info["ceiling_pct"] < 100.0  # the underside never faces a camera above the part
    _, _, _, _, info = env.step(_reachable_action(env))
    ratio = info["coverage_surface"] / info["ceiling_pct"] * 100.0
    assert info["coverage"] == info["coverage_coverable"]
    assert info["coverage_surface"] < info["coverage_coverable"] <= ratio + 1e-9


def test_surface_basis_uses_the_whole_surface_for_the_goal(make):
    env = make(goal_basis="surface", goal_pct=100.0)
    env.reset(seed=0)
    _, _, _, _, info = env.step(_reachable_action(env))
    assert info["coverage"] == info["coverage_surface"]


def test_relative_turns_add_to_the_table_angle_and_match_absolute_ones(make):
    rel, ab = make(turntable="relative").unwrapped, make(turntable="absolute").unwrapped
    rel.reset(seed=0, options={"motor_index": 1})
    ab.reset(seed=0, options={"motor_index": 1})
    for absolute_deg in (30.0, 150.0, 300.0):
        view = View(90.0, 45.0, 0.6, absolute_deg)
        *_, info_rel = rel.step(rel.action_for(view))
        *_, info_abs = ab.step(ab.action_for(view))
        assert info_rel["turntable_deg"] == pytest.approx(absolute_deg, abs=1e-3)
        assert info_rel["coverage"] == info_abs["coverage"]


def test_relative_turns_observe_the_cloud_in_the_table_aligned_frame(make):
    rel, ab = make(turntable="relative").unwrapped, make(turntable="absolute").unwrapped
    for env in (rel, ab):
        env.reset(seed=0, options={"motor_index": 1})
        env.step(env.action_for(View(90.0, 45.0, 0.6, 90.0)))
    # same points, same sampler state: the table-aligned cloud is the object cloud turned 90 deg
    obs_rel, obs_ab = rel._observation()["cloud"], ab._observation()["cloud"]
    np.testing.assert_allclose(obs_rel[:, 0], -obs_ab[:, 1], atol=1e-5)
    np.testing.assert_allclose(obs_rel[:, 1], obs_ab[:, 0], atol=1e-5)
    np.testing.assert_allclose(obs_rel[:, 2], obs_ab[:, 2], atol=1e-6)


def test_info_says_where_each_scan_was_taken_from(make):
    env = make()
    _, info = env.reset(seed=0)
    assert info["camera_object_m"] is None
    u = env.unwrapped
    view = View(90.0, 45.0, 0.6, 0.0)
    _, _, _, _, info = env.step(u.action_for(view))
    assert info["reachable"]
    expected = u.T_object_camera(view)[:3, 3]
    np.testing.assert_allclose(info["camera_object_m"], expected, atol=1e-9)
