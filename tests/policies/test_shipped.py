"""The policies shipped in assets/policies load with their configs and act."""

from pathlib import Path

import numpy as np
import pytest

from agents.env.observation import observation_space
from agents.nextview import DEFAULT_POLICY, POLICY_DIR
from agents.policies import load_policy

SHIPPED = sorted(Path(POLICY_DIR).glob("*.zip"))


def test_a_learned_policy_ships_and_is_the_service_default():
    assert SHIPPED, f"no policy in {POLICY_DIR}"
    assert DEFAULT_POLICY in {p.stem for p in SHIPPED}


@pytest.mark.parametrize("path", SHIPPED, ids=lambda p: p.stem)
def test_each_shipped_policy_loads_acts_and_has_a_model_card(path):
    policy = load_policy(path)
    space = observation_space(policy.n_points)
    space.seed(0)
    action = policy.act(space.sample())
    assert action.shape == ({"3t1r": 4, "3t3r": 6}[policy.action_type],)
    assert np.all(np.abs(action) <= 1.0)
    assert path.with_suffix(".md").is_file(), "model card missing"
    assert path.stat().st_size < 10 * 2**20
