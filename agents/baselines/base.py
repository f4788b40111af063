"""What every planner the evaluation runs looks like: baselines and learned policies alike."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any, Protocol

import numpy as np

if TYPE_CHECKING:
    from agents.env import InspectEnv, View

__all__ = ["Planner", "ViewQueue"]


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


class ViewQueue:
    """Absolute views planned ahead, handed out one action at a time.

    The action is made when the view is taken, not when it is planned: with relative table turns
    it depends on the table angle at that step (``InspectEnv.action_for``).
    """

    def __init__(self, env: InspectEnv | None = None, views: list[View] | None = None) -> None:
        self._env = env
        self._views = list(views or [])

    def next_action(self) -> np.ndarray | None:
        """The action for the next view, or None when none is left."""
        if not self._views or self._env is None:
            return None
        return self._env.action_for(self._views.pop(0))
