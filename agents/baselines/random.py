"""The random baseline: uniform actions, as in the published comparison."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    from agents.env import InspectEnv

__all__ = ["RandomPlanner"]


class RandomPlanner:
    """Uniform actions in [-1, 1]^k, seeded per episode so an evaluation is repeatable."""

    name = "random"

    def __init__(self) -> None:
        self._rng = np.random.default_rng(0)
        self._dim = 4

    def begin_episode(self, env: InspectEnv, seed: int) -> None:
        self._rng = np.random.default_rng(seed)
        self._dim = env.action_space.shape[0]

    def act(self, obs: np.ndarray, info: dict[str, Any]) -> np.ndarray:
        return self._rng.uniform(-1.0, 1.0, self._dim).astype(np.float32)
