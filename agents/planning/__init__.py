"""Next-view planning from what a real cell has: the planner interface (``planner``), the
decision that makes a planner's ranking a reachable view with a planned path (``decision``), the
registry of planner files (``registry``), the learned-policy adapter (``learned``), the shape
prior (``shape_prior``), the object body built from the cloud (``body``) and the errors
(``errors``). The service, the ROS 2 node, the demo and the evaluation use these alone."""

from agents.planning.decision import (
    DEFAULT_FALLBACK,
    STAGES,
    Decision,
    FallbackConfig,
    decide,
    planning_state,
)
from agents.planning.errors import (
    NextViewError,
    NoReachableViewError,
    PolicyMismatchError,
    PolicyUnavailableError,
    UnknownPolicyError,
)
from agents.planning.learned import LearnedPlanner
from agents.planning.planner import NextViewPlanner, PlanningState
from agents.planning.registry import (
    DEFAULT_POLICY,
    POLICY_DIR,
    discover_planners,
    load_planner,
    planner_files,
    resolve_planner_file,
)
from agents.planning.shape_prior import ShapePrior, ShapePriorPlanner

__all__ = [
    "DEFAULT_FALLBACK",
    "DEFAULT_POLICY",
    "POLICY_DIR",
    "STAGES",
    "Decision",
    "FallbackConfig",
    "LearnedPlanner",
    "NextViewError",
    "NextViewPlanner",
    "NoReachableViewError",
    "PlanningState",
    "PolicyMismatchError",
    "PolicyUnavailableError",
    "ShapePrior",
    "ShapePriorPlanner",
    "UnknownPolicyError",
    "decide",
    "discover_planners",
    "load_planner",
    "planner_files",
    "planning_state",
    "resolve_planner_file",
]
