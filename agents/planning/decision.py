"""The next-view decision: a planner's ranking made a reachable view with a planned, timed path.

A cell controller has scanned part of an unknown object and asks where to go next. One decision:

1. the look-at centre of the part is estimated from the cloud
   (``agents.env.observation.p_object_centre``, the environment's own),
2. a planner that reads an encoded observation gets the cloud encoded by
   ``agents.env.observation.encode_observation`` (the environment's own encoding),
3. the planner (``agents.planning.planner.NextViewPlanner``) ranks actions, best first; each
   becomes a ``View`` and a camera pose ``T_base_camera``,
4. the object's collision body is built from the cloud (``cell.set_object(points=...)``),
5. ``cell.reach`` solves IK and checks collision; if none of the ranked views is reachable, a
   bounded, seeded search around the last looks for the nearest reachable one,
6. ``cell.plan`` gives the collision-free, timed joint path from the current configuration.

The result is a ``Decision``; a decision is never a pose without a planned path: when no candidate
is reachable and plannable, ``NoReachableViewError`` says why. The service, the ROS 2 node and the
demo call this one function.
"""

from __future__ import annotations

import itertools
import time
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from typing import TYPE_CHECKING, NamedTuple

import numpy as np

from agents.env.actions import MAPPERS, T_base_camera, View, ViewRanges, absolute_view
from agents.env.observation import encode_observation, observation_yaw_deg, p_object_centre
from agents.planning.body import body_points
from agents.planning.errors import NoReachableViewError, PolicyMismatchError
from agents.planning.planner import NextViewPlanner, PlanningState

if TYPE_CHECKING:
    from agents.cell import Cell, ReachResult

__all__ = ["DEFAULT_FALLBACK", "STAGES", "Decision", "FallbackConfig", "decide", "planning_state"]

# "plan" includes the time parametrisation: cell.plan returns the timed path in one call.
STAGES = ("encode", "policy", "body", "ik", "collision", "plan")


class FallbackConfig(NamedTuple):
    """The bounded search around an unreachable action.

    Attributes:
        radii: standard deviations of the Gaussian perturbations, in action units (the action
            space is [-1, 1] per component), tried from small to large.
        per_radius: candidates drawn per radius.
        max_plans: at most this many reachable candidates are handed to the planner.
        seed: seed of the perturbations (the same request gets the same answer).
    """

    radii: tuple[float, ...] = (0.05, 0.15, 0.35, 0.7)
    per_radius: int = 16
    max_plans: int = 3
    seed: int = 0


DEFAULT_FALLBACK = FallbackConfig()


class Decision(NamedTuple):
    """The next view and how to get there.

    Attributes:
        T_base_camera: 4x4 camera optical frame in the robot base frame [m].
        turntable_deg: table angle to turn to before the scan [deg].
        q_target: (6,) joint configuration of the view [rad].
        t: (N,) path times [s], from 0.
        q_path: (N, 6) joint path [rad] from the current configuration to q_target.
        duration_s: path duration [s].
        fallback_used: the policy's own view was not reachable; a neighbour was taken.
        policy: the deciding policy's name.
        action_type: "3t1r" or "3t3r".
        action: the action taken (the policy's, or the neighbour's) in [-1, 1].
        view: the view the action maps to.
        candidates_tried: candidate views checked for reachability.
        timings_ms: time per stage [ms] (keys: ``STAGES`` and "total").
    """

    T_base_camera: np.ndarray
    turntable_deg: float
    q_target: np.ndarray
    t: np.ndarray
    q_path: np.ndarray
    duration_s: float
    fallback_used: bool
    policy: str
    action_type: str
    action: np.ndarray
    view: View
    candidates_tried: int
    timings_ms: dict[str, float]


class _Clock:
    """Accumulates wall time per stage [ms]: ``with clock("plan"): ...``."""

    def __init__(self) -> None:
        self.ms = dict.fromkeys(STAGES, 0.0)
        self._t0 = time.perf_counter()

    @contextmanager
    def __call__(self, stage: str) -> Iterator[None]:
        t = time.perf_counter()
        try:
            yield
        finally:
            self.ms[stage] += 1e3 * (time.perf_counter() - t)

    def total(self) -> dict[str, float]:
        return {**self.ms, "total": 1e3 * (time.perf_counter() - self._t0)}


def _candidates(action: np.ndarray, fallback: FallbackConfig) -> Iterator[np.ndarray]:
    """The policy's action, then seeded neighbours ordered by distance to it (drawn only when
    the search gets that far: most decisions take the action itself)."""
    yield action
    rng = np.random.default_rng(fallback.seed)
    for radius in fallback.radii:
        noise = rng.normal(0.0, radius, (fallback.per_radius, len(action)))
        ring = np.clip(action + noise, -1.0, 1.0).astype(np.float32)
        order = np.argsort(np.linalg.norm(ring - action, axis=1))
        yield from ring[order]


def _reach(
    cell: Cell, view: View, centre: np.ndarray, q_current: np.ndarray, clock: _Clock
) -> tuple[np.ndarray, ReachResult]:
    """The view's pose and whether the cell reaches it (IK and collision timed apart)."""
    T = T_base_camera(cell, view, centre)
    t0 = time.perf_counter()
    with clock("ik"):
        cell.ik(T)
    ik_ms = 1e3 * (time.perf_counter() - t0)
    with clock("collision"):
        reach = cell.reach(T, view.turntable_deg, q_current)
        free_to_turn = reach.ok and cell.is_valid(q_current, view.turntable_deg)
    # cell.reach solves the IK again before its collision checks: count only the rest.
    clock.ms["collision"] = max(0.0, clock.ms["collision"] - ik_ms)
    if reach.ok and not free_to_turn:
        # The table turns while the arm waits at q_current: it must stay clear at the new angle.
        return T, reach._replace(ok=False, reason="table_turn_blocked")
    return T, reach


def planning_state(
    cell: Cell,
    points_object: np.ndarray,
    scans_done: int,
    turntable_deg: float = 0.0,
    scan_poses: Sequence[tuple[np.ndarray, float]] = (),
) -> PlanningState:
    """The planner's view of a request: the cloud, its centre and the scans' camera poses.

    Args:
        cell: the station (forward kinematics of the scans' joints).
        points_object: (M, 3) observed points in the object frame [m] (M may be 0).
        scans_done: scans taken so far (also the steps: a served answer is always reachable).
        turntable_deg: the table's current angle [deg].
        scan_poses: (joints [rad], table angle [deg]) of each scan so far, as far as known.
    """
    points = np.asarray(points_object, dtype=np.float32).reshape(-1, 3)
    T_object_scans = tuple(cell.fk_object(np.asarray(q), t) for q, t in scan_poses)
    return PlanningState(points, p_object_centre(points), scans_done, scans_done,
                         float(turntable_deg), T_object_scans)  # fmt: skip


def decide(
    cell: Cell,
    policy: NextViewPlanner,
    points_object: np.ndarray,
    q_current: np.ndarray,
    scans_done: int,
    ranges: ViewRanges,
    action_type: str | None = None,
    fallback: FallbackConfig = DEFAULT_FALLBACK,
    turntable_deg: float = 0.0,
    scan_poses: Sequence[tuple[np.ndarray, float]] = (),
) -> Decision:
    """The next reachable view with its planned, timed path.

    The cell's object body is replaced by one built from the cloud (or the nominal envelope when
    fewer than 4 points are given), so the cell must not be shared with a concurrent decision.

    Args:
        cell: the station (mutated: its object body).
        policy: the planner.
        points_object: (M, 3) observed points in the object frame [m] (M may be 0).
        q_current: (6,) the robot's current configuration [rad].
        scans_done: scans taken so far on this part.
        ranges: action ranges (r over the scanner's working distance).
        action_type: "3t1r" | "3t3r"; None: the planner's first variant.
        fallback: the bounded search when no ranked view is reachable.
        turntable_deg: the table's current angle [deg] (relative-turn planners turn from it and
            observe the cloud in the table-aligned frame).
        scan_poses: (joints [rad], table angle [deg]) of each scan so far, as far as known
            (a planner that reads the views taken uses them).

    Returns:
        The decision.

    Raises:
        PolicyMismatchError: the planner does not output ``action_type`` actions.
        NoReachableViewError: no candidate is reachable along a planned path.
    """
    clock = _Clock()
    action_type = action_type or policy.action_types[0]
    if action_type not in policy.action_types:
        raise PolicyMismatchError(
            f"policy {policy.name!r} outputs {list(policy.action_types)} actions, "
            f"not {action_type!r}"
        )
    mapper = MAPPERS[action_type]
    q_current = np.asarray(q_current, dtype=np.float64).reshape(6)
    state = planning_state(cell, points_object, scans_done, turntable_deg, scan_poses)
    points, centre = state.points_object, state.centre
    if policy.n_points > 0:  # it reads an encoded observation
        with clock("encode"):
            rng = np.random.default_rng(fallback.seed)
            observation = encode_observation(
                points, centre, policy.n_points, rng, scans_done, scans_done, policy.max_steps,
                observation_yaw_deg(policy.turntable, turntable_deg),
            )  # fmt: skip
        state = state._replace(observation=observation)
    with clock("policy"):
        proposal = np.asarray(policy.propose(cell, state, mapper, ranges), dtype=np.float32)
    # a ranking of actions, best first; then seeded neighbours of the last
    ranking = np.clip(proposal.reshape(-1, mapper.dim), -1.0, 1.0)
    if not len(ranking):
        raise NoReachableViewError(f"policy {policy.name!r} has no further view", 0)
    candidates = itertools.chain(ranking[:-1], _candidates(ranking[-1], fallback))
    with clock("body"):
        cell.set_object(points=body_points(points))

    reason, tried, plans = "none", 0, 0
    for k, candidate in enumerate(candidates):
        view = absolute_view(mapper.to_view(candidate, ranges), policy.turntable, turntable_deg)
        tried += 1
        T_base_camera, reach = _reach(cell, view, centre, q_current, clock)
        if not reach.ok:
            reason = str(reach.reason)
            continue
        with clock("plan"):
            q_goal = cell.move_goal(T_base_camera, view.turntable_deg, q_current, reach.q)
            plan = cell.plan(q_current, q_goal, view.turntable_deg)
        plans += 1
        if plan.ok:
            return Decision(
                T_base_camera=T_base_camera,
                turntable_deg=float(view.turntable_deg),
                q_target=np.asarray(plan.q[-1], dtype=np.float64),
                t=np.asarray(plan.t, dtype=np.float64),
                q_path=np.asarray(plan.q, dtype=np.float64),
                duration_s=float(plan.duration_s),
                fallback_used=k > 0,
                policy=policy.name,
                action_type=action_type,
                action=candidate,
                view=view,
                candidates_tried=tried,
                timings_ms=clock.total(),
            )
        reason = f"no_path: {plan.reason}"
        if plans >= fallback.max_plans:
            break
    raise NoReachableViewError(reason, tried)
