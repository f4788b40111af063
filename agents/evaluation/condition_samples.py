"""Episodes for the condition report: what the cell holds when the planner stops, with the truth.

Plays the default planner with its own stop (``--stop estimate``) on parts of the returns suite's
conditions and keeps, per episode, what a condition estimator may read (the cumulative cloud in
the object frame and the scans' camera poses) beside what it must not (the manifest's condition
tags and, per component, the share of its true surface the scans covered). The condition model
is fitted on training parts' episodes (``agents.evaluation.condition_fit``) and reported on
held-out ones (``vpp-eval --condition-report``).
"""

from __future__ import annotations

from collections.abc import Iterator, Sequence
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np

from agents.env.conditions import CONDITIONS, condition_motors
from agents.env.motors import manifest_tags
from motorgen.spec import LABELS

__all__ = ["ConditionEpisode", "play_episodes", "true_seen_fractions"]


class ConditionEpisode(NamedTuple):
    """One stopped episode: the estimator's input and the truth.

    Attributes:
        cloud: (M, 3) the cumulative cloud in the object frame [m].
        T_object_scans: (k, 4, 4) the scans' camera poses in the object frame.
        tags: the manifest's condition tags of the part.
        seen: label (``motorgen.spec.LABELS``) -> share of its true surface samples covered
            (absent: the part has no such surface).
        condition, motor_id: where the part came from.
        placement: how it lay.
        coverage_pct: the true coverage at the stop.
    """

    cloud: np.ndarray
    T_object_scans: np.ndarray
    tags: list[str]
    seen: dict[str, float]
    condition: str
    motor_id: str
    placement: dict[str, Any]
    coverage_pct: float


def true_seen_fractions(env: Any, labels_path: Path) -> dict[str, float]:
    """Per label, the share of the part's coverage samples of that label the scans covered (the
    simulator's truth of what was seen; a label with no samples is left out)."""
    assets = env.assets
    face_labels = np.load(labels_path, allow_pickle=False)
    labels = face_labels[assets.coverage.face_ids]
    covered = assets.coverage.covered
    out = {}
    for index, name in enumerate(LABELS):
        at = labels == index
        if at.any():
            out[name] = float(covered[at].mean())
    return out


def play_episodes(
    conditions: Sequence[str],
    parts: int,
    split: str,
    seed: int = 0,
    agent: str | None = None,
    env_kwargs: dict[str, Any] | None = None,
) -> Iterator[ConditionEpisode]:
    """The default planner (or ``agent``) with the estimate stop on ``parts`` parts of each
    condition's ``split``, one stopped episode at a time."""
    from agents.env import make_env
    from agents.evaluation.episode import run_episode
    from agents.evaluation.planners import make_planner, stop_env_kwargs
    from agents.planning.registry import DEFAULT_POLICY

    planner = make_planner(agent or DEFAULT_POLICY, "estimate")
    for name in conditions:
        condition = CONDITIONS[name]
        motors = condition_motors(condition.parts, parts, split)
        tags = manifest_tags(motors)
        kwargs = {**(env_kwargs or {}), **planner.env_kwargs(), **stop_env_kwargs("estimate")}
        env = make_env(**kwargs, motors=str(motors), split=split, placement=condition.placement)
        u = env.unwrapped
        for i in range(min(parts, len(u.motors))):
            record = run_episode(env, planner, seed + i, i)
            entry = u.motors.entries[i]
            yield ConditionEpisode(
                cloud=np.asarray(u.cloud(), dtype=np.float32),
                T_object_scans=np.asarray(u.T_object_scans, dtype=np.float64).reshape(-1, 4, 4),
                tags=tags[entry.motor_id],
                seen=true_seen_fractions(u, entry.path.with_suffix(".labels.npy")),
                condition=name,
                motor_id=entry.motor_id,
                placement=record.placement,
                coverage_pct=record.coverage,
            )
        env.close()
