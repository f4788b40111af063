"""What every planner the evaluation runs looks like: baselines and learned policies alike."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any, Protocol

import numpy as np

if TYPE_CHECKING:
    from agents.env import InspectEnv

__all__ = ["Planner"]


class Planner(Protocol):
    """A view planner driven through the environment.

    ``begin_episode`` is called after each reset with the unwrapped environment: an oracle (set
    cover) may read the model from it, an agent that only sees the cloud ignores it. ``act`` returns
    the next action, or None when the planner has no further view to offer (the fixed heuristic
    after its six views), which ends the episode.
    """

    name: str

    def begin_episode(self, env: InspectEnv, seed: int) -> None: ...

    def act(self, obs: np.ndarray, info: dict[str, Any]) -> np.ndarray | None: ...
