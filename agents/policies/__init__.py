"""Learned policies: the PCN point-cloud encoder and the one policy loader all users share."""

from agents.policies.load import ALGORITHMS, LoadedPolicy, PolicyError, PolicyPlanner, load_policy
from agents.policies.pcn import PCNExtractor

__all__ = [
    "ALGORITHMS",
    "LoadedPolicy",
    "PCNExtractor",
    "PolicyError",
    "PolicyPlanner",
    "load_policy",
]
