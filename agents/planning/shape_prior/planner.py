"""The shape prior as a next-view planner: served by the service and evaluated as it is."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from agents.env.actions import MAPPERS
from agents.planning.shape_prior.prior import ShapePrior

if TYPE_CHECKING:
    from agents.cell import Cell
    from agents.env.actions import ActionMapper, ViewRanges
    from agents.planning.planner import PlanningState
    from agents.scanner import CameraModel

__all__ = ["ShapePriorPlanner"]


class ShapePriorPlanner:
    """Set cover's candidate views ranked by their expected new surface over the library parts
    that explain the cloud (``NextViewPlanner``).

    The views already scanned count as seen: the candidates nearest to the scans' camera poses
    (``ShapePrior.nearest_views``), and what a scan off the candidates showed (ray cast on the
    hypotheses' meshes: a manual or another planner's scan), so a stateless request, a session
    and an evaluation episode rank alike. The best ``max_candidates`` are proposed as
    absolute-turn actions; the caller takes the first the cell can take.

    Args:
        prior: the rendered library.
        name: the registry name.
        max_candidates: candidates proposed, best first.
    """

    kind = "shape_prior"
    action_types = tuple(MAPPERS)
    turntable = "absolute"  # its candidates name the table angle to turn to
    n_points = 0  # reads the cloud itself
    max_steps = 10

    def __init__(self, prior: ShapePrior, name: str = "shape_prior", max_candidates: int = 40):
        if max_candidates < 1:
            raise ValueError(f"max_candidates = {max_candidates} must be >= 1")
        self.prior, self.name, self.max_candidates = prior, name, max_candidates
        # every candidate's action per action type, made once (40 conversions were ~1 ms a call)
        self._actions: dict[tuple[str, ViewRanges], np.ndarray] = {}

    @classmethod
    def load(cls, path: str | Path) -> ShapePriorPlanner:
        return cls(ShapePrior.load(path), Path(path).stem)

    def check(self, cell: Cell, camera: CameraModel) -> None:
        """Refuse a seat or scanner the prior was not rendered for (``ShapePrior.check``)."""
        self.prior.check(cell, camera)

    def propose(
        self, cell: Cell, state: PlanningState, mapper: ActionMapper, ranges: ViewRanges
    ) -> np.ndarray:
        taken, off_grid = self.prior.split_scans(cell, state.centre, state.T_object_scans)
        ranked = self.prior.ranking(state.points_object, taken, off_grid)[: self.max_candidates]
        key = (mapper.name, ranges)
        if key not in self._actions:
            self._actions[key] = np.stack([mapper.to_action(v, ranges) for v in self.prior.views])
        return self._actions[key][ranked]
