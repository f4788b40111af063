"""A trained SB3 policy as a next-view planner: the service's, the ROS node's and the
evaluation's one adapter of ``agents.policies.load.LoadedPolicy``.

A survey-start policy (``agents.policies.canonical``) ranks its survey or retake first and its
network's action second, so the caller falls back to the network where the cell cannot take the
first: the rule depends only on the scans done and the cloud, so a stateless request gets the
same answer as a session or an evaluation episode.
"""

from __future__ import annotations

import threading
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from agents.planning.errors import PolicyUnavailableError
from agents.policies.errors import PolicyError
from agents.policies.files import LoadedPolicy, read_policy_config
from motorgen.card import sha256_file

if TYPE_CHECKING:
    from agents.cell import Cell
    from agents.env.actions import ActionMapper, ViewRanges
    from agents.planning.planner import PlanningState

__all__ = ["LearnedPlanner"]


def _load_policy(path: str | Path, torch_threads: int | None) -> LoadedPolicy:
    """The policy of ``path``, torch imported now and, with ``torch_threads``, its threads
    pinned first."""
    from agents.policies.load import load_policy, pin_torch_threads  # torch: at first use

    if torch_threads is not None:
        pin_torch_threads(torch_threads)
    return load_policy(path)


class LearnedPlanner:
    """A policy from ``<name>.zip`` + ``<name>.json`` (``NextViewPlanner``).

    Args:
        policy: the loaded policy, or (``deferred``) its configuration alone, the model loaded
            at the first decision.
    """

    kind = "learned"

    def __init__(self, policy: LoadedPolicy) -> None:
        self._policy: LoadedPolicy | None = policy if policy.model is not None else None
        self._settings = policy  # what it was trained for: read from its config alone
        self.name = policy.name
        self.action_types = (policy.action_type,)
        self.n_points = policy.n_points
        self.max_steps = policy.max_steps
        self.turntable = policy.turntable
        self._path: Path | None = None
        self._sha256: str | None = None
        self._torch_threads: int | None = None
        self._lock = threading.Lock()  # one torch forward pass (or the one load) at a time

    @classmethod
    def load(cls, path: str | Path, torch_threads: int | None = None) -> LearnedPlanner:
        """Load ``path``; with ``torch_threads``, pin this process's torch threads first (a
        decision is one observation: more threads only wait on each other)."""
        return cls(_load_policy(path, torch_threads))

    @classmethod
    def deferred(
        cls, path: str | Path, sha256: str | None = None, torch_threads: int | None = None
    ) -> LearnedPlanner:
        """The planner of ``path`` with its model loaded at the first decision, not now: a
        service worker serves within seconds of starting, and a policy no request names costs
        nothing (0.6 s and ~40 MB each, loaded). The configuration is read now. With ``sha256``
        (the policy lock's hash, checked when the folder was opened), the file is checked
        again right before it is unpickled: it may have been replaced since. Torch itself is
        imported then (with ``torch_threads``, its threads pinned then), not at start.

        Raises:
            PolicyError: the configuration is missing or not a policy's.
        """
        path = Path(path)
        planner = cls(read_policy_config(path))
        planner._path, planner._sha256, planner._torch_threads = path, sha256, torch_threads
        return planner

    @property
    def policy(self) -> LoadedPolicy:
        """The loaded policy (loaded now if deferred).

        Raises:
            PolicyUnavailableError: the file changed since its hash was checked, or does not
                load.
        """
        if self._policy is None:
            with self._lock:
                if self._policy is None:
                    self._policy = self._load_deferred()
        return self._policy

    def _load_deferred(self) -> LoadedPolicy:
        path = self._path
        if path is None:
            raise PolicyUnavailableError(f"policy {self.name!r} has no model and no file")
        try:
            if self._sha256 is not None and sha256_file(path) != self._sha256:
                raise PolicyError(f"{path.name} changed since its hash was checked against "
                                  "the lock: restart to check it again")  # fmt: skip
            return _load_policy(path, self._torch_threads)
        except (PolicyError, OSError, ValueError) as exc:
            raise PolicyUnavailableError(f"policy {self.name!r} is not available: {exc}") from exc

    def env_kwargs(self) -> dict[str, Any]:
        """The environment arguments the policy's observation and actions assume (evaluation)."""
        env = self._settings.config["env"]
        keys = ("action_type", "n_points", "scanner", "binning")
        return {k: env[k] for k in keys if k in env} | {"turntable": self._settings.turntable}

    def propose(
        self, cell: Cell, state: PlanningState, mapper: ActionMapper, ranges: ViewRanges
    ) -> np.ndarray:
        observation = state.observation
        if observation is None:
            raise ValueError(f"{self.name} reads an encoded observation: the caller encodes it")
        policy = self.policy
        with self._lock:
            action = policy.act(observation)
            survey = policy.survey
            first = (
                None
                if survey is None
                else survey.action(observation, state.scans_done, mapper, ranges)
            )
        return action[None] if first is None else np.stack([first, action])
