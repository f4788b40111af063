"""Who ends an episode: the simulator's truth (the oracle), or a rule a real cell can run.

``vpp-eval --stop oracle`` (the default) ends an episode when the true coverage reaches the goal:
what every evaluation did before a cell could know when it is done. The other stops run with the
environment's ``end_at_goal=False`` and end the episode themselves (the wrapped planner's ``act``
returns None):

- ``estimate``: the coverage estimate's stop rule (``agents.inspection``), the service's ``done``;
  ``estimate@C`` at another confidence C (the service's ``VPP_STOP_CONFIDENCE``, default 0.98),
  so that the scans a bolder or a more careful stop costs can be measured,
- ``fixed``: a fixed scan count, the smallest that reached the goal on >= 98 % of the training
  episodes (``fixed_n`` of the calibration record),
- ``change``: stop when the last scan added fewer than X % new occupied voxels to the cloud, X
  tuned on training episodes (``change_pct``), the model-free rule of MA-SCVP's kind.

Every wrapper records the estimate after each scan (``estimates``), so each stop's episodes also
say how good the estimate was.
"""

from __future__ import annotations

from dataclasses import replace
from typing import TYPE_CHECKING, Any

import numpy as np

from agents.baselines import Planner
from agents.inspection import CoverageEstimator, StopConfig

if TYPE_CHECKING:
    from agents.env import InspectEnv

__all__ = ["STOPS", "StoppingPlanner", "parse_stop"]

STOPS = ("oracle", "estimate", "fixed", "change")


def parse_stop(stop: str) -> tuple[str, float | None]:
    """(kind, confidence) of a stop's name: one of ``STOPS``, or ``estimate@C`` with C the stop
    rule's confidence (``StopConfig.confidence``, in (0.5, 1)).

    Raises:
        ValueError: another name, or a confidence that is no number in range.
    """
    kind, at, value = stop.partition("@")
    if kind not in STOPS or (at and kind != "estimate"):
        raise ValueError(f"stop {stop!r} must be one of {list(STOPS)} or estimate@C")
    if not at:
        return kind, None
    try:
        confidence = float(value)
        StopConfig(confidence=confidence)
    except ValueError as exc:
        raise ValueError(f"stop {stop!r}: the confidence after @ must be in (0.5, 1)") from exc
    return kind, confidence


class StoppingPlanner:
    """A planner whose episodes end by ``stop`` (see the module docstring).

    Args:
        planner: the planner deciding the views.
        stop: one of ``STOPS`` or ``estimate@C`` (``parse_stop``).
        estimator: the coverage estimator (its stop settings, its calibration's tuned baselines).

    Raises:
        ValueError: ``stop`` names no stop.
    """

    def __init__(self, planner: Planner, stop: str, estimator: CoverageEstimator) -> None:
        kind, confidence = parse_stop(stop)
        if confidence is not None:
            stop_config = replace(estimator.stop, confidence=confidence)
            estimator = CoverageEstimator(estimator.prior, estimator.calibration, stop_config)
        self.planner, self.stop, self.estimator = planner, kind, estimator
        # one agent may run under several stops in one table
        self.name = planner.name if stop == "oracle" else f"{planner.name} [{stop}]"
        record = estimator.calibration.record
        self.fixed_n = int(record.get("fixed_n", estimator.stop.max_scans))
        self.change_pct = float(record.get("change_pct", 0.0))
        self.estimates: list[dict[str, Any]] = []
        self.stop_reason: str | None = None
        self._env: InspectEnv | None = None
        self._voxels: list[int] = []

    def env_kwargs(self) -> dict[str, Any]:
        kwargs = getattr(self.planner, "env_kwargs", None)
        return kwargs() if kwargs is not None else {}

    @property
    def episode_info(self) -> dict[str, Any]:
        return dict(getattr(self.planner, "episode_info", {}))

    def begin_episode(self, env: InspectEnv, seed: int) -> None:
        self.planner.begin_episode(env, seed)
        self._env, self.estimates, self.stop_reason, self._voxels = env, [], None, [0]

    def act(self, obs: Any, info: dict[str, Any]) -> np.ndarray | None:
        env = self._env
        if env is None:
            raise RuntimeError("call begin_episode() before act()")
        if self._estimate_new_scan(env):
            return None
        return self.planner.act(obs, info)

    def finish(self) -> None:
        """Estimate the last scan of an episode the environment ended (goal or step limit)."""
        if self._env is not None and self.stop_reason is None:
            self._estimate_new_scan(self._env)

    def _estimate_new_scan(self, env: InspectEnv) -> bool:
        """Estimate a scan not estimated yet; True when the stop ends the episode here."""
        if env.scans > len(self.estimates):
            cloud = env.cloud()
            estimate = self.estimator.estimate(cloud, env.scans, env.T_object_scans, env.cell)
            decision = self.estimator.done(estimate)
            self.estimates.append({**estimate.as_dict(), "done": decision.done,
                                   "truth_pct": float(env.psi)})  # fmt: skip
            self._voxels.append(len(cloud))
            reason = self._reason(decision.reason, env.scans)
            if reason is not None and self.stop != "oracle":
                self.stop_reason = reason
                return True
        return False

    def _reason(self, estimate_reason: str | None, scans: int) -> str | None:
        if self.stop in ("estimate", "oracle"):
            return estimate_reason
        if scans >= self.estimator.stop.max_scans:
            return "scan_cap"
        if self.stop == "fixed" and scans >= self.fixed_n:
            return "fixed"
        if self.stop == "change" and scans >= 2:
            added = 100.0 * (self._voxels[-1] - self._voxels[-2]) / max(self._voxels[-2], 1)
            if added < self.change_pct:
                return "change"
        return None
