"""Load a trained view-planning policy: one loader for the evaluation, the service and the demo.

A policy is an SB3 ``.zip`` with a ``<name>.json`` beside it holding the training config (algorithm,
action variant, observation size, environment arguments). The config says how to build the
observation the policy expects, so every user encodes clouds the same way.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from stable_baselines3 import PPO, SAC
from stable_baselines3.common.base_class import BaseAlgorithm

if TYPE_CHECKING:
    from agents.env import InspectEnv

__all__ = ["ALGORITHMS", "LoadedPolicy", "PolicyError", "PolicyPlanner", "load_policy"]

ALGORITHMS: dict[str, type[BaseAlgorithm]] = {"sac": SAC, "ppo": PPO}


class PolicyError(ValueError):
    """A policy file is missing, unreadable, or does not match its config."""


@dataclass(frozen=True)
class LoadedPolicy:
    """A policy and what it was trained for.

    Attributes:
        name: the file stem, e.g. "sac_dense_3t1r".
        model: the SB3 algorithm (only ``predict`` is used).
        config: the training config written next to the model.
    """

    name: str
    model: BaseAlgorithm
    config: dict[str, Any]

    @property
    def action_type(self) -> str:
        return str(self.config["env"]["action_type"])

    @property
    def n_points(self) -> int:
        return int(self.config["env"]["n_points"])

    @property
    def max_steps(self) -> int:
        """The step budget of the episodes it was trained on (its progress feature's scale)."""
        return int(self.config["env"].get("max_steps", 10))

    @property
    def turntable(self) -> str:
        """How its table component is read ("absolute" for policies trained before the option)."""
        return str(self.config["env"].get("turntable", "absolute"))

    def act(self, observation: dict[str, np.ndarray]) -> np.ndarray:
        """Deterministic action for one observation of ``agents.env.observation_space``."""
        action, _ = self.model.predict(observation, deterministic=True)
        return np.asarray(action, dtype=np.float32)


def _config_path(path: Path) -> Path:
    return path.with_suffix(".json")


def load_policy(path: str | Path) -> LoadedPolicy:
    """Load ``<path>.zip`` and its ``<path>.json`` config on the CPU.

    Raises:
        PolicyError: the files are missing or inconsistent.
    """
    path = Path(path)
    if not path.is_file():
        raise PolicyError(f"policy {path} not found")
    config_path = _config_path(path)
    if not config_path.is_file():
        raise PolicyError(f"policy config {config_path} not found (written by vpp-train)")
    config = json.loads(config_path.read_text())
    algo = config.get("algo")
    if algo not in ALGORITHMS:
        raise PolicyError(f"{config_path}: algo {algo!r} must be one of {sorted(ALGORITHMS)}")
    model = ALGORITHMS[algo].load(path, device="cpu")
    expected = (int(config["env"]["n_points"]), 3)
    cloud_space = getattr(model.observation_space, "spaces", {}).get("cloud")
    if cloud_space is None or tuple(cloud_space.shape) != expected:
        raise PolicyError(
            f"{path}: observation {model.observation_space} does not hold a cloud of {expected}"
        )
    return LoadedPolicy(path.stem, model, config)


class PolicyPlanner:
    """A trained policy as a planner of the evaluation (it sees only the observation)."""

    def __init__(self, policy: LoadedPolicy) -> None:
        self.policy = policy
        self.name = policy.name

    @classmethod
    def load(cls, path: str | Path) -> PolicyPlanner:
        return cls(load_policy(path))

    def env_kwargs(self) -> dict[str, Any]:
        """The environment arguments the policy's observation and actions assume."""
        env = self.policy.config["env"]
        keys = ("action_type", "n_points", "scanner", "binning")
        return {k: env[k] for k in keys if k in env} | {"turntable": self.policy.turntable}

    def begin_episode(self, env: InspectEnv, seed: int) -> None:
        if env.config.action_type != self.policy.action_type:
            raise PolicyError(
                f"policy {self.name} outputs {self.policy.action_type} actions, "
                f"the environment expects {env.config.action_type}"
            )

    def act(self, obs: dict[str, np.ndarray], info: dict[str, Any]) -> np.ndarray:
        return self.policy.act(obs)
