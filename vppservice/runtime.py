"""What one service process holds: the decision policies and a pool of cells.

A ``Cell`` carries the object's collision body as mutable state, so a decision holds one cell of
the pool for its whole duration; concurrent requests use different cells or wait for one, and
``Admission`` bounds how many may wait (back-pressure: beyond that, 503 with ``Retry-After``).
"""

from __future__ import annotations

import gc
import logging
import os
import subprocess
import threading
from collections import deque
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from importlib.metadata import PackageNotFoundError, version
from pathlib import Path
from typing import NamedTuple

import numpy as np

from agents.cell import Cell
from agents.cell.config import DEFAULT_YAML, load_config
from agents.cell.timing import warm_up
from agents.env.actions import ViewRanges
from agents.inspection import (
    Calibration,
    ConditionEstimator,
    ConditionModel,
    ConditionReport,
    CoverageEstimate,
    CoverageEstimator,
    StopConfig,
    StopDecision,
)
from agents.planning import (
    DEFAULT_POLICY,
    Decision,
    FallbackConfig,
    NextViewPlanner,
    NoReachableViewError,
    UnknownPolicyError,
    decide,
    discover_planners,
)
from agents.planning.shape_prior import ShapePriorPlanner
from agents.policies.errors import PolicyError
from agents.policies.files import verify_policy_lock
from agents.scanner import CameraModel
from vppservice.cloud_input import frame_transform
from vppservice.errors import CellBusyError, NotReadyError, OverloadedError
from vppservice.settings import ServiceSettings

__all__ = ["Admission", "BuildInfo", "CellPool", "Runtime", "RuntimeLoader", "build_info"]

log = logging.getLogger("vppservice")
_REPO = Path(__file__).resolve().parents[1]


class BuildInfo(NamedTuple):
    """What code answers: the package version and the source's commit."""

    version: str
    commit: str


def build_info() -> BuildInfo:
    """The package version and commit (``VPP_COMMIT``, else git, else "unknown")."""
    try:
        package_version = version("motorvpp")
    except PackageNotFoundError:
        package_version = "unknown"
    commit = os.environ.get("VPP_COMMIT", "")
    if not commit:
        try:
            git = subprocess.run(
                ["git", "-C", str(_REPO), "rev-parse", "HEAD"],
                capture_output=True, text=True, timeout=5.0, check=False,
            )  # fmt: skip
            commit = git.stdout.strip() if git.returncode == 0 else ""
        except (OSError, subprocess.TimeoutExpired):
            commit = ""
    return BuildInfo(package_version, commit or "unknown")


class Admission:
    """At most ``limit`` requests deciding or waiting for a cell in this process at once.

    Without a bound, a burst queues threads on the cell pool until each times out after
    ``cell_wait_s``; with it, the excess is told at once to come back (503, ``Retry-After``).

    Args:
        limit: cells + the queue length.
        retry_after_s: the ``Retry-After`` the refusals carry [s].
    """

    def __init__(self, limit: int, retry_after_s: int) -> None:
        self.limit = limit
        self.retry_after_s = retry_after_s
        self.active = 0
        self._lock = threading.Lock()

    @contextmanager
    def enter(self) -> Iterator[None]:
        """Hold a place, or OverloadedError when all are taken."""
        with self._lock:
            if self.active >= self.limit:
                raise OverloadedError(
                    f"{self.active} requests are deciding or waiting for a cell (at most "
                    f"{self.limit}); retry later",
                    self.retry_after_s,
                )
            self.active += 1
        try:
            yield
        finally:
            with self._lock:
                self.active -= 1


class _Handover:
    """A waiter of ``CellPool``: the cell it is handed, and the event that says so."""

    def __init__(self) -> None:
        self.cell: Cell | None = None
        self.ready = threading.Event()


class CellPool:
    """A fixed set of cells handed out one request at a time, first come first served.

    A released cell goes straight to the longest waiting request. A plain queue lets a request
    that arrives just as a cell comes back take it before the waiters it wakes (they then wait
    again), so under load some requests wait several decisions longer than others: the tail.

    Args:
        cells: the cells (built from the same configuration).
        wait_s: how long ``hold`` waits for a free cell [s].
        retry_after_s: the ``Retry-After`` of a request that waited in vain [s].
    """

    def __init__(self, cells: list[Cell], wait_s: float, retry_after_s: int = 1) -> None:
        self._free = list(cells)
        self._waiting: deque[_Handover] = deque()
        self._lock = threading.Lock()
        self.size = len(cells)
        self.wait_s = wait_s
        self.retry_after_s = retry_after_s
        self.template = cells[0]

    def _take(self) -> Cell:
        with self._lock:
            if self._free and not self._waiting:
                return self._free.pop()
            handover = _Handover()
            self._waiting.append(handover)
        handover.ready.wait(self.wait_s)
        with self._lock:
            if handover.cell is None:  # nobody handed one over in time
                self._waiting.remove(handover)
                raise CellBusyError(
                    f"all {self.size} cells stayed busy for {self.wait_s} s; retry later",
                    self.retry_after_s,
                )
        return handover.cell

    def _give_back(self, cell: Cell) -> None:
        with self._lock:
            if self._waiting:
                handover = self._waiting.popleft()
                handover.cell = cell
                handover.ready.set()
            else:
                self._free.append(cell)

    @contextmanager
    def hold(self) -> Iterator[Cell]:
        """A cell for the caller alone; it goes back to the pool (or to the longest waiting
        request) on exit."""
        cell = self._take()
        try:
            yield cell
        finally:
            self._give_back(cell)


def _folder_problem(policy_dir: Path) -> str:
    """Why ``policy_dir`` offers no policy file, beyond the file being absent ("" if readable)."""
    if not policy_dir.is_dir():
        return f"; policy folder {policy_dir} does not exist"
    if not os.access(policy_dir, os.R_OK | os.X_OK):
        return f"; policy folder {policy_dir} is not readable by uid {os.getuid()}"
    return f" in {policy_dir}"


class Runtime:
    """Loaded policies and cells, and the decision for one request.

    Args:
        settings: the service settings.
    """

    def __init__(self, settings: ServiceSettings) -> None:
        self.settings = settings
        camera = CameraModel.load(settings.scanner)
        self.ranges = ViewRanges(r_m=(camera.min_distance_m, camera.max_distance_m))
        # The policies are pickles: their hashes are checked before any of them is loaded. A
        # missing or unreadable folder offers no file to check (or load): the heuristic alone.
        readable = _folder_problem(settings.policy_dir).startswith(" in ")
        self.policy_sha256 = (
            verify_policy_lock(settings.policy_dir, settings.allow_unlocked_policies)
            if readable
            else {}
        )
        self.policies: dict[str, NextViewPlanner] = discover_planners(
            camera, settings.policy_dir,
            deferred=self.policy_sha256 if settings.defer_policies else None,
            torch_threads=settings.torch_threads,
        )  # fmt: skip
        config = load_config(settings.cell_yaml or DEFAULT_YAML)  # read once, one Cell per cell
        self.cells = CellPool(
            [Cell(config) for _ in range(settings.cells)], settings.cell_wait_s,
            settings.retry_after_s,
        )  # fmt: skip
        for name, chosen in list(self.policies.items()):
            check = getattr(chosen, "check", None)  # a prior is rendered for one seat and scanner
            if check is not None:
                try:
                    check(self.cells.template, camera)
                except PolicyError as exc:
                    log.error("policy %s not served: %s", name, exc)
                    del self.policies[name]
        # A deployment whose default policy is missing (or whose folder is unreadable) still
        # starts: /health answers 503 with this reason, so a supervisor does not restart it in a
        # loop, and the policies that did load (the heuristic at least) keep answering.
        self.unavailable: str | None = None
        if settings.policy not in self.policies:
            self.unavailable = (
                f"default policy {settings.policy!r} is not one of {sorted(self.policies)}"
                f"{_folder_problem(settings.policy_dir)}"
            )
            log.error("%s", self.unavailable)
        # The coverage estimate answers beside every decision, whatever policy decides: it reads
        # the default prior's hypotheses (the shape prior planner's own, so one fit serves both).
        self.estimator = _estimator(self.policies, settings)
        self.admission = Admission(settings.cells + settings.max_queue, settings.retry_after_s)
        self.fallback = FallbackConfig(seed=settings.seed)
        # A cell of its own for the clouds' frames (~11 MB): a request that held a pool cell for
        # its camera pose would wait for the pool twice.
        self._frames, self._frames_lock = Cell(config), threading.Lock()
        self._condition: ConditionEstimator | None = None
        self._condition_lock = threading.Lock()

    @property
    def joint_limits(self) -> tuple[np.ndarray, np.ndarray]:
        """(lower, upper) joint limits [rad]."""
        return self.cells.template.lower, self.cells.template.upper

    def frame_transform(self, frame: str, joints: np.ndarray, turntable_deg: float) -> np.ndarray:
        """4x4 ``T_object_<frame>`` (``vppservice.cloud_input.frame_transform``)."""
        with self._frames_lock:  # fk mutates the cell's kinematics data
            return frame_transform(self._frames, frame, joints, turntable_deg)

    def policy(self, name: str | None) -> NextViewPlanner:
        """The named policy, or the default one."""
        if name is None and self.unavailable:
            raise NotReadyError(self.unavailable)
        name = self.settings.policy if name is None else name
        if name not in self.policies:
            raise UnknownPolicyError(f"policy {name!r} is not one of {sorted(self.policies)}")
        return self.policies[name]

    def decide(
        self,
        points: np.ndarray,
        frame: str,
        joints: np.ndarray,
        turntable_deg: float,
        scans_done: int,
        policy: str | None,
        action_type: str | None,
        scan_poses: Sequence[tuple[np.ndarray, float]] = (),
    ) -> Decision:
        """One next-view decision on a cell of the pool (see ``agents.planning.decision.decide``).

        Args:
            points: (M, 3) cloud [m] in ``frame``.
            frame: "object" (the part's frame at ``turntable_deg``) or "base".
            joints: (6,) current configuration [rad].
            turntable_deg: current table angle [deg].
            scans_done: scans taken so far.
            policy: policy name, or None for the default.
            action_type: "3t1r" | "3t3r" | None (the policy's own).
            scan_poses: (joints [rad], table angle [deg]) of the scans so far, as far as known.
        """
        chosen = self.policy(policy)
        with self.cells.hold() as cell:
            if frame == "base" and len(points):
                T_object_base = np.linalg.inv(cell.T_base_object(turntable_deg))
                points = points @ T_object_base[:3, :3].T + T_object_base[:3, 3]
            try:
                return decide(
                    cell, chosen, points, joints, scans_done, self.ranges, action_type,
                    self.fallback, turntable_deg, scan_poses,
                )  # fmt: skip
            except NoReachableViewError as exc:
                # Say so when the cause is where the robot stands, not where it should go.
                if cell.is_valid(joints, turntable_deg):
                    raise
                pairs = cell.colliding_pairs(joints, turntable_deg)
                reason = f"current joints collide at {turntable_deg} deg: {pairs}"
                raise NoReachableViewError(reason, exc.tried) from None

    def condition(
        self, points_object: np.ndarray, scan_poses: Sequence[tuple[np.ndarray, float]]
    ) -> ConditionReport:
        """The condition report of a session's cloud (object frame) and its scans' poses.

        The condition estimator (its intact references, ~14 s to build at first use, then read
        from the user cache) is made on the first report, not at start: a worker must serve
        decisions within seconds of starting.

        Raises:
            NotReadyError: no shape prior is served (it says how the part lies).
            ValueError: the cloud is too small to compare.
        """
        if self.estimator is None:
            raise NotReadyError("no shape prior is served: no condition report")
        with self._condition_lock:
            if self._condition is None:
                self._condition = ConditionEstimator(self.estimator.prior, ConditionModel.load())
            estimator = self._condition
        with self._frames_lock:
            cell = self._frames
            T_object_scans = [cell.fk_object(np.asarray(q), t) for q, t in scan_poses]
        with self._condition_lock:  # one report at a time: it is seconds of one core
            return estimator.report(points_object, T_object_scans)

    def estimate(
        self,
        points_object: np.ndarray,
        scans_done: int,
        scan_poses: Sequence[tuple[np.ndarray, float]] = (),
    ) -> tuple[CoverageEstimate, StopDecision] | None:
        """The coverage estimate of a request's cloud (object frame, as ``decide`` read it) and
        the stop rule's answer (None when no prior is loaded to estimate with)."""
        if self.estimator is None:
            return None
        with self._frames_lock:  # fk mutates the cell's kinematics data
            cell = self._frames
            T_object_scans = [cell.fk_object(np.asarray(q), t) for q, t in scan_poses]
            estimate = self.estimator.estimate(points_object, scans_done, T_object_scans, cell)
        return estimate, self.estimator.done(estimate)


def _estimator(
    policies: dict[str, NextViewPlanner], settings: ServiceSettings
) -> CoverageEstimator | None:
    """The estimator on the served default prior (or the first shape prior on offer)."""
    priors = [p for p in policies.values() if isinstance(p, ShapePriorPlanner)]
    preferred = [p for p in priors if p.name == DEFAULT_POLICY] or priors
    if not preferred:
        log.warning("no shape prior is served: answers carry no coverage estimate")
        return None
    stop = StopConfig(goal_pct=settings.goal_pct, confidence=settings.stop_confidence,
                      max_scans=settings.max_scans)  # fmt: skip
    return CoverageEstimator(preferred[0].prior, Calibration.load(), stop)


class RuntimeLoader:
    """Builds the runtime on a background thread, off the event loop.

    The application's startup awaits it (``create_app``): a uvicorn worker accepts connections
    only after its startup, so no request reaches a worker that is still loading, and the
    supervisor's pings are answered meanwhile by uvicorn's own thread.
    """

    def __init__(self, settings: ServiceSettings) -> None:
        self.settings = settings
        self.runtime: Runtime | None = None
        self.error: str | None = None
        self.build = build_info()
        self._done = threading.Event()
        self._thread = threading.Thread(target=self._load, name="vpp-load", daemon=True)

    def start(self) -> None:
        """Start loading (once: later calls, e.g. a second lifespan startup, do nothing)."""
        if self._thread.ident is None:
            self._thread.start()

    def _load(self) -> None:
        try:
            self.runtime = Runtime(self.settings)
            # What was loaded lives as long as the process: out of the collector's sight, a full
            # collection no longer walks its ~150,000 objects (55 ms with the GIL held on 2
            # cores, added to every request in flight: the load's latency tail).
            gc.collect()
            gc.freeze()
            # toppra (~0.5 s of imports) for the first path that is not a straight line
            threading.Thread(target=warm_up, name="vpp-warm-up", daemon=True).start()
        except Exception as exc:  # reported by /health; the process stays up to say why
            log.exception("loading the policies and cells failed")
            self.error = f"{type(exc).__name__}: {exc}"
        finally:
            self._done.set()

    def wait(self, timeout_s: float | None) -> bool:
        """Block until loading ends; True if the runtime is ready."""
        self._done.wait(timeout_s)
        return self.runtime is not None

    @property
    def status(self) -> str:
        if self.runtime is not None:
            return "degraded" if self.runtime.unavailable else "ready"
        return "failed" if self.error else "loading"

    def get(self) -> Runtime:
        """The runtime, or NotReadyError while loading or after a failed load."""
        if self.runtime is None:
            raise NotReadyError(
                f"service not ready ({self.status}): {self.error or 'loading'}",
                self.settings.retry_after_s,
            )
        return self.runtime
