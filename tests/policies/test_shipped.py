"""The policies shipped in assets/policies load with their configs and act."""

from pathlib import Path

import numpy as np
import pytest

from agents.cell import Cell
from agents.env.actions import ViewRanges
from agents.env.observation import observation_space
from agents.nextview import DEFAULT_POLICY, POLICY_DIR, decide, discover_policies
from agents.policies import load_policy
from agents.scanner import CameraModel
from vppservice.demo import SimulatedStation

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


def test_each_shipped_policy_plans_a_reachable_view_from_a_scanned_cloud():
    """What the service does with each: the decision core on a real scan of a generated motor."""
    camera = CameraModel.load()
    ranges = ViewRanges(r_m=(camera.min_distance_m, camera.max_distance_m))
    policies = discover_policies(camera, ranges, POLICY_DIR)
    station, cell = SimulatedStation.generated(3, camera.replace(binning=8)), Cell.default()
    first = decide(cell, policies["heuristic"], np.zeros((0, 3)), station.q, 0, ranges)
    station.scan(first.q_target, first.turntable_deg)
    for path in SHIPPED:
        policy = policies[path.stem]
        d = decide(cell, policy, station.cloud(2048), station.q, 1, ranges)
        assert d.policy == path.stem and d.action_type == policy.action_types[0]
        assert np.allclose(d.q_path[0], station.q) and cell.check_path(d.q_path, d.turntable_deg)
