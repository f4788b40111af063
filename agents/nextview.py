"""The next-view decision: what the service, the demo and the evaluation share.

A cell controller has scanned part of an unknown object and asks where to go next. One decision:

1. the look-at centre of the part is estimated from the cloud
   (``agents.env.observation.p_object_centre``, the environment's own),
2. the cloud becomes the policy's observation through ``agents.env.observation``'s
   ``encode_observation`` (the environment's own encoding),
3. the policy's action becomes a ``View`` and a camera pose ``T_base_camera``,
4. the object's collision body is built from the cloud (``cell.set_object(points=...)``),
5. ``cell.reach`` solves IK and checks collision; if the policy's own pose is not reachable, a
   bounded, seeded search around the action looks for the nearest reachable one,
6. ``cell.plan`` gives the collision-free, timed joint path from the current configuration.

The result is a ``Decision``; a decision is never a pose without a planned path: when no candidate
is reachable and plannable, ``NoReachableViewError`` says why.
"""

from __future__ import annotations

import itertools
import threading
import time
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from pathlib import Path
from typing import TYPE_CHECKING, NamedTuple, Protocol

import numpy as np
from scipy.spatial import ConvexHull, QhullError

from agents.assets import asset_path
from agents.baselines.heuristic import HeuristicPlanner
from agents.env.actions import (
    MAPPERS,
    ActionMapper,
    T_base_camera,
    View,
    ViewRanges,
    absolute_view,
)
from agents.env.observation import encode_observation, observation_yaw_deg, p_object_centre
from agents.policies import LoadedPolicy, load_policy
from agents.policies.scorer import ScorerPolicy, load_scorer
from agents.policies.shape_prior import ShapePrior
from agents.scanner import CameraModel

if TYPE_CHECKING:
    from agents.cell import Cell, ReachResult

__all__ = [
    "DEFAULT_POLICY",
    "NOMINAL_ENVELOPE_M",
    "POLICY_DIR",
    "STAGES",
    "Decision",
    "DecisionPolicy",
    "FallbackConfig",
    "HeuristicPolicy",
    "LearnedPolicy",
    "NextViewError",
    "NoReachableViewError",
    "PolicyMismatchError",
    "ShapePriorPolicy",
    "UnknownPolicyError",
    "body_points",
    "decide",
    "discover_policies",
    "envelope_points",
]

POLICY_DIR = asset_path("policies")
# The policy the service and the demo use when none is named: the shape prior
# (assets/policies/shape_prior.md), the one planner at 100 % success on every condition of the
# returns suite (the PPO policies replay a nominal routine: 70-90 % on turned, standing and mixed
# parts); on nominal parts it needs 4.80 scans against ppo_dense_3t1r's 4.10 (docs/results.md).
# "heuristic" is the fixed stand-in. One line, or VPP_POLICY.
DEFAULT_POLICY = "shape_prior"

# Half-extents x, y and height z [m] of the box assumed to hold an unseen part: larger than every
# generated motor (at most 0.265 x 0.164 x 0.174 m over seeds 0-7), so the arm keeps clear of it.
NOMINAL_ENVELOPE_M = (0.14, 0.085, 0.18)
MIN_BODY_POINTS = 4  # fewer points span no volume: the nominal envelope stands in
MIN_BODY_EXTENT_M = 0.005  # a thinner cloud is padded to this thickness [m]

# "plan" includes the time parametrisation: cell.plan returns the timed path in one call.
STAGES = ("encode", "policy", "body", "ik", "collision", "plan")


class NextViewError(Exception):
    """Root of the errors a next-view decision raises."""


class UnknownPolicyError(NextViewError, KeyError):
    """A policy name that the registry does not hold."""

    def __str__(self) -> str:
        return str(self.args[0])


class PolicyMismatchError(NextViewError, ValueError):
    """The request asks for an action variant the policy does not output."""


class NoReachableViewError(NextViewError):
    """Neither the policy's view nor any searched neighbour is reachable along a planned path.

    Attributes:
        reason: the last failure reason of the cell (e.g. "out_of_reach", "collision", "no_path").
        tried: how many candidate views were checked.
    """

    def __init__(self, reason: str, tried: int) -> None:
        super().__init__(f"no reachable view among {tried} candidates (last reason: {reason})")
        self.reason = reason
        self.tried = tried


def _box_corners(lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """The 8 corners of the axis-aligned box [lo, hi] [m]."""
    (x0, y0, z0), (x1, y1, z1) = lo, hi
    return np.array([[x, y, z] for x in (x0, x1) for y in (y0, y1) for z in (z0, z1)])


def envelope_points(half_extents_m: tuple[float, float, float] = NOMINAL_ENVELOPE_M) -> np.ndarray:
    """Corners of the box assumed to hold an unseen part (object frame, z from 0 up) [m]."""
    hx, hy, hz = half_extents_m
    return _box_corners(np.array([-hx, -hy, 0.0]), np.array([hx, hy, hz]))


def body_points(points_object: np.ndarray) -> np.ndarray:
    """The points the object's collision body is the hull of: the cloud's hull vertices.

    The convex hull of the hull's vertices (and of their drop to the seat, which the cell adds)
    is the hull of the whole cloud, and coal builds it from ~100 vertices much faster than from
    thousands of points. A cloud with fewer than 4 points spans no volume: the nominal envelope
    stands in. A flat, collinear or repeated-point cloud (thinner than ``MIN_BODY_EXTENT_M`` along
    an axis) gets its bounding box padded to that thickness: coal's hull needs a volume, and the
    box holds the hull, so the body stays conservative.

    Args:
        points_object: (M, 3) observed points in the object frame [m].

    Returns:
        (K, 3) float64 points [m].
    """
    pts = np.asarray(points_object, dtype=np.float64).reshape(-1, 3)
    if len(pts) < MIN_BODY_POINTS:
        return envelope_points()
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    if np.min(hi - lo) >= MIN_BODY_EXTENT_M:
        try:
            return pts[ConvexHull(pts).vertices]
        except QhullError:
            pass  # numerically flat: the padded box below
    pad = 0.5 * np.maximum(MIN_BODY_EXTENT_M - (hi - lo), 0.0)
    return _box_corners(lo - pad, hi + pad)


# --- decision policies ---------------------------------------------------------------------------


class DecisionPolicy(Protocol):
    """What proposes the next action: a learned policy or a fixed stand-in.

    A policy with ``reads_cloud`` (the shape prior, ``ShapePriorPolicy``) proposes from the
    cloud itself and the poses the scans were taken from (``propose_cloud``) instead of from an
    encoded observation.

    Attributes:
        name: registry name.
        kind: "learned", "scorer", "shape_prior" or "heuristic".
        action_types: the action variants it can output.
        n_points: rows of the observation it reads (0: none, the observation is not built).
    """

    name: str
    kind: str
    action_types: tuple[str, ...]
    n_points: int
    max_steps: int
    turntable: str  # "absolute" or "relative": how its actions' table component is read

    def propose(
        self, observation: dict[str, np.ndarray] | None, scans_done: int, mapper: ActionMapper
    ) -> np.ndarray:
        """The action in [-1, 1]^mapper.dim for this observation (None when n_points is 0), or
        (n, mapper.dim) actions ranked best first (a scorer's candidates, a survey-start policy's
        survey view and its network's action): ``decide`` tries them in that order, then
        searches around the last."""
        ...


class LearnedPolicy:
    """A trained SB3 policy from ``assets/policies/<name>.zip`` (loaded with ``load_policy``).

    A survey-start policy (``agents.policies.canonical``) proposes its survey or retake first and
    its network's action second, so ``decide`` falls back to the network where the cell cannot
    take the first.

    Args:
        policy: the loaded policy.
        ranges: the action ranges (the survey's distance becomes an action through them).
    """

    kind = "learned"

    def __init__(self, policy: LoadedPolicy, ranges: ViewRanges) -> None:
        self.policy = policy
        self.ranges = ranges
        self.name = policy.name
        self.action_types = (policy.action_type,)
        self.n_points = policy.n_points
        self.max_steps = policy.max_steps
        self.turntable = policy.turntable
        self._lock = threading.Lock()  # one torch forward pass at a time per model

    def propose(self, observation: np.ndarray, scans_done: int, mapper: ActionMapper) -> np.ndarray:
        with self._lock:
            action = self.policy.act(observation)
            survey = self.policy.survey
            first = None if survey is None else survey.action(
                observation, scans_done, mapper, self.ranges
            )
        return action if first is None else np.stack([first, action])


class ShapePriorPolicy:
    """A shape prior (``agents.policies.shape_prior``) as the service's decision policy.

    It ranks set cover's candidate views by their expected new surface over the library parts
    that explain the cloud, the views already scanned counted as seen (the candidates nearest
    to the poses the scans were taken from), and proposes the best ``max_candidates`` as
    absolute-turn actions: ``decide`` takes the first the cell reaches along a planned path.

    Args:
        prior: the rendered library.
        ranges: the action ranges.
        name: the registry name.
        max_candidates: candidates proposed, best first.
    """

    kind = "shape_prior"
    action_types = tuple(MAPPERS)
    n_points = 0  # reads the cloud itself
    max_steps = 10
    turntable = "absolute"  # its candidates name the table angle to turn to
    reads_cloud = True

    def __init__(
        self, prior: ShapePrior, ranges: ViewRanges, name: str, max_candidates: int = 40
    ) -> None:
        self.prior, self.ranges, self.name = prior, ranges, name
        self.max_candidates = max_candidates
        # every candidate's action per action type, made once (40 conversions were ~1 ms a call)
        self._actions: dict[str, np.ndarray] = {}

    def propose_cloud(
        self, cell: Cell, points_object: np.ndarray, centre: np.ndarray,
        T_object_scans: Sequence[np.ndarray], mapper: ActionMapper,
    ) -> np.ndarray:  # fmt: skip
        """(n, mapper.dim) actions, best first, for the cloud and the scans' camera poses in
        the object frame (each at the table angle it was taken at)."""
        taken = self.prior.nearest_views(cell, centre, T_object_scans)
        ranked = self.prior.ranking(points_object, taken)[: self.max_candidates]
        actions = self._actions.get(mapper.name)
        if actions is None:
            actions = np.stack([mapper.to_action(v, self.ranges) for v in self.prior.views])
            self._actions[mapper.name] = actions
        return actions[ranked]

    def propose(self, observation: None, scans_done: int, mapper: ActionMapper) -> np.ndarray:
        raise TypeError(f"{self.name} reads the cloud: decide() calls propose_cloud")


# The published heuristic's six views, then a second ring lower down (theta 67.5 deg, the sector's
# edge) so a controller that keeps asking gets new surface instead of the same six views again.
DEFAULT_RINGS = (HeuristicPlanner(), HeuristicPlanner(theta_deg=67.5))


class HeuristicPolicy:
    """The fixed heuristic of the published comparison, indexed by the number of scans done.

    Each ring is a ``HeuristicPlanner`` (one pose, the table turned 360 / n_views per scan); the
    first ring is the published heuristic, and the rings follow each other, then repeat. It
    reads no observation, so it serves any action variant.

    Args:
        camera: the scanner model (its focus distance is the heuristic's distance).
        ranges: the action ranges.
        rings: the heuristic planners, in order.
    """

    kind = "heuristic"
    action_types = tuple(MAPPERS)
    n_points = 0  # reads no observation
    max_steps = 10
    turntable = "absolute"  # its views name the table angle to turn to

    def __init__(
        self,
        camera: CameraModel,
        ranges: ViewRanges,
        rings: tuple[HeuristicPlanner, ...] = DEFAULT_RINGS,
    ) -> None:
        self.name = rings[0].name
        views = [v for ring in rings for v in ring.views(camera.focus_distance_m)]
        self._actions = {
            name: [mapper.to_action(view, ranges) for view in views]
            for name, mapper in MAPPERS.items()
        }

    def propose(self, observation: np.ndarray, scans_done: int, mapper: ActionMapper) -> np.ndarray:
        actions = self._actions[mapper.name]
        return actions[scans_done % len(actions)].copy()


def discover_policies(
    camera: CameraModel, ranges: ViewRanges, policy_dir: str | Path = POLICY_DIR
) -> dict[str, DecisionPolicy]:
    """The decision policies on offer: every ``<name>.zip`` (SB3) and ``<name>.pt`` (next-view
    scorer) of ``policy_dir``, and the heuristic.

    Args:
        camera: the scanner model.
        ranges: the action ranges.
        policy_dir: folder of trained policies (each ``.zip`` with its ``.json`` config).

    Returns:
        name -> policy; the heuristic under "heuristic".
    """
    policies: dict[str, DecisionPolicy] = {}
    heuristic = HeuristicPolicy(camera, ranges)
    policies[heuristic.name] = heuristic
    directory = Path(policy_dir)
    if directory.is_dir():
        for path in sorted(directory.glob("*.zip")):
            learned = LearnedPolicy(load_policy(path), ranges)
            policies[learned.name] = learned
        for path in sorted(directory.glob("*.pt")):
            if path.name.endswith(".yaw.pt"):  # a survey-start policy's estimator
                continue
            net, _ = load_scorer(path)
            policies[path.stem] = ScorerPolicy(net, ranges, path.stem)
        for path in sorted(directory.glob("*.npz")):
            prior = ShapePrior.load(path)
            policies[path.stem] = ShapePriorPolicy(prior, ranges, path.stem)
    return policies


# --- the decision --------------------------------------------------------------------------------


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


def decide(
    cell: Cell,
    policy: DecisionPolicy,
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
        policy: the decision policy.
        points_object: (M, 3) observed points in the object frame [m] (M may be 0).
        q_current: (6,) the robot's current configuration [rad].
        scans_done: scans taken so far on this part.
        ranges: action ranges (r over the scanner's working distance).
        action_type: "3t1r" | "3t3r"; None: the policy's first variant.
        fallback: the bounded search when the policy's view is not reachable.
        turntable_deg: the table's current angle [deg] (relative-turn policies turn from it and
            observe the cloud in the table-aligned frame).
        scan_poses: (joints [rad], table angle [deg]) of each scan so far, as far as known
            (only a policy that ``reads_cloud`` uses them).

    Returns:
        The decision.

    Raises:
        PolicyMismatchError: the policy does not output ``action_type`` actions.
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
    points = np.asarray(points_object, dtype=np.float32).reshape(-1, 3)
    q_current = np.asarray(q_current, dtype=np.float64).reshape(6)
    centre = p_object_centre(points)
    rng = np.random.default_rng(fallback.seed)
    obs = None
    if policy.n_points > 0:  # the heuristic reads no observation
        with clock("encode"):
            # the service never returns an unreachable view: steps and scans are both scans_done
            obs = encode_observation(
                points,
                centre,
                policy.n_points,
                rng,
                scans_done,
                scans_done,
                policy.max_steps,
                observation_yaw_deg(policy.turntable, turntable_deg),
            )
    with clock("policy"):
        if getattr(policy, "reads_cloud", False):
            T_object_scans = [cell.fk_object(np.asarray(q), t) for q, t in scan_poses]
            raw = policy.propose_cloud(cell, points, centre, T_object_scans, mapper)
        else:
            raw = policy.propose(obs, scans_done, mapper)
        proposal = np.asarray(raw, dtype=np.float32)
    # one action, or a ranking of actions, best first; then seeded neighbours of the last
    ranking = np.clip(proposal.reshape(-1, mapper.dim), -1.0, 1.0)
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
            plan = cell.plan(q_current, reach.q, view.turntable_deg)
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
