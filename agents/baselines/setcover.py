"""Greedy set cover over sampled reachable views: the analytic, model-based reference.

Analytic view planners know the part's model: they discretise candidate sensor poses, score what
each would capture, and pick greedily by marginal gain (the classic approximation of the set
covering problem). This planner does exactly that through the environment's oracle
(``InspectEnv.visible_mask``), so its views obey the same reachability and visibility rules as
every other planner; its mean scan count is the reference a learned agent is held against. The
picked views are then taken in the order that moves the arm least (``agents.baselines.ordering``;
``order="gain"`` keeps the greedy order).
"""

from __future__ import annotations

import itertools
import time
import weakref
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from agents.baselines.base import ViewQueue
from agents.baselines.ordering import order_for_motion
from agents.env.actions import View, ViewRanges
from agents.scanner.reachable import greedy_cover

if TYPE_CHECKING:
    from agents.env import InspectEnv

__all__ = ["ORDERS", "SetCoverGrid", "SetCoverPlanner", "candidate_masks"]

# shortest arm path over the picked views, or the order they were picked in
ORDERS = ("motion", "gain")


@dataclass(frozen=True)
class SetCoverGrid:
    """The candidate views: a grid over the action ranges.

    Attributes:
        n_phi, n_theta, n_r, n_turntable: grid points per dimension (ends included for phi, theta,
            r; the turntable grid spans 360 deg without repeating 0).
    """

    n_phi: int = 5
    n_theta: int = 3
    n_r: int = 2
    n_turntable: int = 12

    def poses(self, ranges: ViewRanges) -> list[tuple[float, float, float]]:
        """(phi_deg, theta_deg, r_m) of each arm pose of the grid."""
        phis = np.linspace(*ranges.phi_deg, self.n_phi)
        thetas = np.linspace(*ranges.theta_deg, self.n_theta)
        r_lo, r_hi = ranges.r_m
        # the near half of the working range: far views see more but coarser, near ones reach less
        rs = np.linspace(r_lo + 0.1 * (r_hi - r_lo), r_lo + 0.5 * (r_hi - r_lo), self.n_r)
        return [tuple(map(float, p)) for p in itertools.product(phis, thetas, rs)]

    def views(self, env: InspectEnv) -> list[View]:
        return self.views_in(env.ranges)

    def views_in(self, ranges: ViewRanges) -> list[View]:
        """Every grid view, index ``pose * n_turntable + table step`` (absolute table angles)."""
        tables = np.arange(self.n_turntable) * 360.0 / self.n_turntable
        return [View(*pose, float(t)) for pose, t in itertools.product(self.poses(ranges), tables)]


# candidate masks per clamped part (MotorAssets), grid and arm state: set cover and the optimal
# planner score the same candidates from the same start state, once
_MASKS: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def candidate_masks(env: InspectEnv, grid: SetCoverGrid) -> tuple[list[View], np.ndarray, int]:
    """The grid's views the cell can reach from the current state and that see something, with
    the coverage samples each would capture (remembered per part, grid and arm state).

    Returns:
        (views, (V, S) bool masks, number of grid views tried).
    """
    key = (grid, env.q.tobytes(), env.turntable_deg)
    memo = _MASKS.setdefault(env.assets, {})
    if key not in memo:
        memo.clear()  # one state per part is what the planners ask for
        memo[key] = _candidate_masks(env, grid)
    return memo[key]


def _candidate_masks(env: InspectEnv, grid: SetCoverGrid) -> tuple[list[View], np.ndarray, int]:
    views, masks = [], []
    candidates = grid.views(env)
    for view in candidates:
        mask = env.visible_mask(view)
        if mask is not None and mask.any():
            views.append(view)
            masks.append(mask)
    n_samples = env.assets.coverage.n_samples
    return views, np.asarray(masks, dtype=bool).reshape(-1, n_samples), len(candidates)


class SetCoverPlanner:
    """Greedy marginal-gain selection until the goal coverage or the step budget.

    Args:
        grid: the candidate views.
        order: "motion" (default: the picked views in the order that moves the arm least) or
            "gain" (the order they were picked).

    Attributes:
        last_plan_time_s: compute time of the last episode's plan [s] (candidate scoring included).
        last_candidates: (reachable, total) candidate counts of the last plan.
    """

    name = "setcover"

    def __init__(self, grid: SetCoverGrid | None = None, order: str = "motion") -> None:
        if order not in ORDERS:
            raise ValueError(f"order {order!r} must be one of {ORDERS}")
        self.grid = grid or SetCoverGrid()
        self.order = order
        self._queue = ViewQueue()
        self.last_plan_time_s = 0.0
        self.last_candidates = (0, 0)

    def begin_episode(self, env: InspectEnv, seed: int) -> None:
        t0 = time.perf_counter()
        views, masks, n_candidates = candidate_masks(env, self.grid)
        self.last_candidates = (len(views), n_candidates)
        picked = [views[i] for i in _greedy_cover(masks, env.assets.coverage.covered, env)]
        if self.order == "motion":
            picked = order_for_motion(env, picked)
        self._queue = ViewQueue(env, picked)
        self.last_plan_time_s = time.perf_counter() - t0

    def act(self, obs: Any, info: dict[str, Any]) -> np.ndarray | None:
        return self._queue.next_action()


def _greedy_cover(masks: np.ndarray, covered: np.ndarray, env: InspectEnv) -> list[int]:
    """Indices of views picked by marginal gain on the samples that count towards the goal."""
    if not len(masks):
        return []
    counted = env.counted_samples()
    goal = env.config.goal_pct / 100.0 * np.count_nonzero(counted)
    return greedy_cover(masks & counted, covered & counted, goal, env.config.max_steps)
