"""What the cell learns about the part in the clamp from its scans alone: how much of it has been
covered and whether it is done (``coverage``, ``calibration``, ``stop``), and, built on that, what
condition the part is in (``condition``). Read by the service, the ROS 2 node, the demo and the
evaluation; it knows neither HTTP nor ROS."""

from agents.inspection.calibration import Calibration
from agents.inspection.condition import ConditionEstimator, ConditionReport
from agents.inspection.condition_model import ConditionModel
from agents.inspection.coverage import CoverageEstimate, CoverageEstimator, EstimateFeatures
from agents.inspection.stop import StopConfig, StopDecision, stop_decision

__all__ = [
    "Calibration",
    "ConditionEstimator",
    "ConditionModel",
    "ConditionReport",
    "CoverageEstimate",
    "CoverageEstimator",
    "EstimateFeatures",
    "StopConfig",
    "StopDecision",
    "stop_decision",
]
