"""Load a trained view-planning policy: one loader for the evaluation, the service and the demo.

The folder's lock and each policy's configuration are read without torch
(``agents.policies.files``); this module imports torch and SB3 and unpickles the model.
"""

from __future__ import annotations

from pathlib import Path

import torch
from stable_baselines3 import PPO, SAC
from stable_baselines3.common.base_class import BaseAlgorithm

from agents.policies.canonical import SurveyPlan
from agents.policies.errors import PolicyError, PolicyLockError
from agents.policies.files import (
    ALGORITHM_NAMES,
    LOCK_NAME,
    LoadedPolicy,
    read_policy_config,
    verify_policy_lock,
)

__all__ = [
    "ALGORITHMS",
    "LOCK_NAME",
    "LoadedPolicy",
    "PolicyError",
    "PolicyLockError",
    "load_policy",
    "pin_torch_threads",
    "read_policy_config",
    "verify_policy_lock",
]

_CLASSES: dict[str, type[BaseAlgorithm]] = {"sac": SAC, "ppo": PPO}
ALGORITHMS = {name: _CLASSES[name] for name in ALGORITHM_NAMES}  # a name without a class fails here


def pin_torch_threads(threads: int = 1) -> None:
    """Set torch's intra-op threads for this process (decisions: one observation at a time).

    A single observation is too small to share: with torch's default pool (one thread per core)
    the policy stage took 61.8 ms median against 1.6 ms on one thread (issue 14, 2 cores), and the
    threads of concurrent requests fight for the same cores.

    Args:
        threads: intra-op threads (>= 1).
    """
    if threads < 1:
        raise PolicyError(f"torch threads must be >= 1, got {threads}")
    torch.set_num_threads(threads)


def load_policy(path: str | Path) -> LoadedPolicy:
    """Load ``<path>.zip`` and its ``<path>.json`` config on the CPU.

    Raises:
        PolicyError: the files are missing or inconsistent.
    """
    path = Path(path)
    config = read_policy_config(path).config
    algo = config["algo"]
    model = ALGORITHMS[algo].load(path, device="cpu")
    expected = (int(config["env"]["n_points"]), 3)
    cloud_space = getattr(model.observation_space, "spaces", {}).get("cloud")
    if cloud_space is None or tuple(cloud_space.shape) != expected:
        raise PolicyError(
            f"{path}: observation {model.observation_space} does not hold a cloud of {expected}"
        )
    survey = None
    if config["env"].get("survey"):
        survey = SurveyPlan.for_policy(path, config["env"]["survey"])
    return LoadedPolicy(path.stem, model, config, survey)
