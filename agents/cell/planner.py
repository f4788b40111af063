"""Joint-space planning: a straight line first, then OMPL RRTConnect, every path re-checked
densely by the same collision model before it is returned."""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import NamedTuple

import numpy as np
from ompl import base as ob
from ompl import geometric as og
from ompl import util as ou

from agents.cell.config import PlannerConfig

ou.setLogLevel(ou.LOG_NONE)


class GeometricPath(NamedTuple):
    """Result of geometric planning: waypoints (K x 6) [rad] or a failure reason."""

    ok: bool
    waypoints: np.ndarray
    reason: str
    method: str


def densify(q_path: np.ndarray, step_rad: float) -> np.ndarray:
    """Linear interpolation of a joint path so no joint moves more than step_rad per step.

    Args:
        q_path: (K, 6) waypoints [rad], K >= 1.
        step_rad: largest per-joint step [rad].

    Returns:
        (M, 6) configurations including every waypoint [rad].
    """
    if len(q_path) < 2:
        return np.asarray(q_path, dtype=float)
    seg = np.diff(q_path, axis=0)
    n = np.maximum(1, np.ceil(np.abs(seg).max(axis=1) / step_rad).astype(int))
    pieces = [q_path[i] + np.outer(np.arange(n[i]) / n[i], seg[i]) for i in range(len(seg))]
    pieces.append(q_path[-1:])
    return np.concatenate(pieces)


class JointPlanner:
    """RRTConnect over the arm's joint box with a Python validity callback."""

    def __init__(
        self,
        lower: np.ndarray,
        upper: np.ndarray,
        is_free: Callable[[np.ndarray], bool],
        cfg: PlannerConfig,
    ) -> None:
        """Set up the OMPL problem once.

        Args:
            lower: (6,) joint lower limits [rad].
            upper: (6,) joint upper limits [rad].
            is_free: q [rad] -> True if the configuration is collision-free (the caller binds
                the turntable angle).
            cfg: budgets and dense check step.
        """
        self._cfg = cfg
        self._is_free = is_free
        self._step = math.radians(cfg.check_step_deg)
        self._space = ob.RealVectorStateSpace(6)
        bounds = ob.RealVectorBounds(6)
        for i in range(6):
            bounds.setLow(i, float(lower[i]))
            bounds.setHigh(i, float(upper[i]))
        self._space.setBounds(bounds)
        self._ss = og.SimpleSetup(self._space)
        self._buf = np.zeros(6)
        self._ss.setStateValidityChecker(self._state_ok)
        si = self._ss.getSpaceInformation()
        # Fraction of the space extent (8 pi wide for most joints): ~1.4 deg between checks.
        si.setStateValidityCheckingResolution(0.002)
        self._ss.setPlanner(og.RRTConnect(si))

    def _state_ok(self, state: ob.State) -> bool:
        buf = self._buf
        for i in range(6):
            buf[i] = state[i]
        return self._is_free(buf)

    def path_is_free(self, q_path: np.ndarray) -> bool:
        """Dense re-check: every configuration at most check_step_deg apart per joint."""
        return all(self._is_free(q) for q in densify(q_path, self._step))

    def plan(self, q_start: np.ndarray, q_goal: np.ndarray) -> GeometricPath:
        """Straight line if it is free, otherwise RRTConnect plus shortcutting, re-checked.

        Args:
            q_start: (6,) valid start [rad].
            q_goal: (6,) valid goal [rad].

        Returns:
            The waypoints, or ok=False with the reason "no_path" after all attempts.
        """
        line = np.stack([q_start, q_goal])
        if self.path_is_free(line):
            return GeometricPath(True, line, "", "straight")
        for _ in range(self._cfg.attempts):
            waypoints = self._rrt(q_start, q_goal)
            if waypoints is not None and self.path_is_free(waypoints):
                return GeometricPath(True, waypoints, "", "rrtconnect")
        return GeometricPath(False, np.empty((0, 6)), "no_path", "rrtconnect")

    def _rrt(self, q_start: np.ndarray, q_goal: np.ndarray) -> np.ndarray | None:
        ss = self._ss
        ss.clear()
        start, goal = self._space.allocState(), self._space.allocState()
        for i in range(6):
            start[i], goal[i] = float(q_start[i]), float(q_goal[i])
        ss.setStartAndGoalStates(start, goal)
        if not ss.solve(self._cfg.solve_time_s) or not ss.haveExactSolutionPath():
            return None
        if self._cfg.simplify_time_s > 0.0:
            ss.simplifySolution(self._cfg.simplify_time_s)
        path = ss.getSolutionPath()
        out = np.array(
            [[path.getState(k)[i] for i in range(6)] for k in range(path.getStateCount())]
        )
        out[0], out[-1] = q_start, q_goal
        return out
