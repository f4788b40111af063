"""The view-planning environment (gymnasium id ``motorvpp/Inspect-v0``), registered on import."""

import gymnasium as gym

from agents.env.actions import MAPPERS, ActionMapper, View, ViewRanges
from agents.env.inspect_env import EnvConfig, InspectEnv
from agents.env.motors import MotorSet, MotorSetError, split_of
from agents.env.rewards import REWARDS, RewardInput, dense_reward, sparse_reward

ENV_ID = "motorvpp/Inspect-v0"

if ENV_ID not in gym.registry:
    gym.register(ENV_ID, entry_point="agents.env.inspect_env:InspectEnv", max_episode_steps=None)


def make_env(**kwargs: object) -> gym.Env:
    """``gymnasium.make(ENV_ID, **kwargs)`` (the id's registration needs this module imported)."""
    return gym.make(ENV_ID, **kwargs)


__all__ = [
    "ENV_ID",
    "MAPPERS",
    "REWARDS",
    "ActionMapper",
    "EnvConfig",
    "InspectEnv",
    "MotorSet",
    "MotorSetError",
    "RewardInput",
    "View",
    "ViewRanges",
    "dense_reward",
    "make_env",
    "sparse_reward",
    "split_of",
]
