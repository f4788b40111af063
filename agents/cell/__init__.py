"""The UR10e inspection cell: kinematics, closed-form IK, collision, planning and timing."""

from agents.cell.cell import Cell, PlanResult, ReachResult
from agents.cell.config import DEFAULT_YAML, CellConfig, load_config
from agents.cell.errors import CellConfigError, CellError, CellInputError
from agents.cell.ik import UR10E_DH, ik_closed_form
from agents.cell.object_body import ObjectBody
from agents.cell.stand_in import stand_in_motor
from agents.cell.views import LOOKAT_HEIGHT_M, T_turntable_view

__all__ = [
    "DEFAULT_YAML",
    "LOOKAT_HEIGHT_M",
    "UR10E_DH",
    "Cell",
    "CellConfig",
    "CellConfigError",
    "CellError",
    "CellInputError",
    "ObjectBody",
    "PlanResult",
    "ReachResult",
    "T_turntable_view",
    "ik_closed_form",
    "load_config",
    "stand_in_motor",
]
