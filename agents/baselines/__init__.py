"""Baseline view planners run through the same environment as the learned agents."""

from agents.baselines.base import Planner
from agents.baselines.heuristic import HeuristicPlanner
from agents.baselines.random import RandomPlanner
from agents.baselines.setcover import SetCoverGrid, SetCoverPlanner

__all__ = ["HeuristicPlanner", "Planner", "RandomPlanner", "SetCoverGrid", "SetCoverPlanner"]
