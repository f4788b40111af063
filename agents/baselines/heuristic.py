"""The fixed heuristic of the published comparison: one camera pose, the table turned 60 deg a scan.

The study places the camera at a fixed viewpoint above the table, aligned horizontally (image rows
level), and turns the motor 60 deg per acquisition, six acquisitions in all. We read "above the
table" as the middle of the view sector facing the robot (phi 90 deg, theta 45 deg) at the scanner's
focus distance; all three are arguments.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from agents.baselines.base import ViewQueue
from agents.env.actions import View

if TYPE_CHECKING:
    from agents.env import InspectEnv

__all__ = ["HeuristicPlanner"]


class HeuristicPlanner:
    """Six scans from one pose, turntable 0, 60, ..., 300 deg; then it stops.

    Args:
        phi_deg: azimuth of the fixed pose [deg].
        theta_deg: polar angle of the fixed pose [deg].
        r_m: distance to the part's centre [m]; None: the scanner's focus distance.
        n_views: number of scans (the table turns 360 / n_views between them).
    """

    name = "heuristic"

    def __init__(
        self,
        phi_deg: float = 90.0,
        theta_deg: float = 45.0,
        r_m: float | None = None,
        n_views: int = 6,
    ) -> None:
        if n_views < 1:
            raise ValueError(f"n_views = {n_views} must be >= 1")
        self.phi_deg, self.theta_deg, self.r_m, self.n_views = phi_deg, theta_deg, r_m, n_views
        self._queue = ViewQueue()

    def views(self, focus_distance_m: float) -> list[View]:
        """The fixed views: one pose, the table at 0, 360 / n, ... deg (absolute)."""
        r_m = self.r_m if self.r_m is not None else focus_distance_m
        step_deg = 360.0 / self.n_views
        return [View(self.phi_deg, self.theta_deg, r_m, k * step_deg) for k in range(self.n_views)]

    def begin_episode(self, env: InspectEnv, seed: int) -> None:
        self._queue = ViewQueue(env, self.views(env.camera.focus_distance_m))

    def act(self, obs: Any, info: dict[str, Any]) -> np.ndarray | None:
        return self._queue.next_action()
