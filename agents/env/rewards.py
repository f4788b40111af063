"""Reward functions of the method we implement, selected by name through ``REWARDS``.

Both are functions of the coverage history alone so that the environment, the tests and any
re-scoring of logged episodes compute the same numbers.
"""

from __future__ import annotations

from typing import NamedTuple, Protocol

__all__ = ["REWARDS", "RewardInput", "dense_reward", "sparse_reward"]


class RewardInput(NamedTuple):
    """What a reward needs to know about one step.

    Attributes:
        psi_prev: coverage before the step [%].
        psi: coverage after the step [%].
        n_scans: acquisitions taken so far in the episode (this step's included).
        done: the episode ends with this step (goal reached or step budget used up).
        goal_pct: coverage goal [%].
    """

    psi_prev: float
    psi: float
    n_scans: int
    done: bool
    goal_pct: float


class RewardFn(Protocol):
    def __call__(self, step: RewardInput) -> float: ...


def dense_reward(step: RewardInput) -> float:
    """R_dense = delta Psi / (100 - Psi_prev): the share of the still uncovered surface gained.

    Its maximum is 1 (everything still uncovered captured at once); an unreachable pose, which takes
    no scan, earns 0.
    """
    remaining = 100.0 - step.psi_prev
    if remaining <= 0.0:
        return 0.0
    return (step.psi - step.psi_prev) / remaining


def sparse_reward(step: RewardInput) -> float:
    """R_sparse = Psi / n_scans at the end of a successful episode, -1 at the end of a failed one.

    Intermediate steps earn 0: the agent only learns whether and how cheaply it reached the goal.
    """
    if not step.done:
        return 0.0
    if step.psi >= step.goal_pct and step.n_scans > 0:
        return step.psi / step.n_scans
    return -1.0


REWARDS: dict[str, RewardFn] = {"dense": dense_reward, "sparse": sparse_reward}
