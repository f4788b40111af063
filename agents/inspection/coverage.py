"""How much of the part the scans have covered, estimated without the part's model.

The cell has no CAD of a returned core, only its clouds. The shape prior's hypotheses (library
parts in the clampings that explain the cloud, ``agents.planning.shape_prior``) each say what a
complete scan of such a part would show: a hypothesis' own coverage is the share of its viewable
samples that the cloud explains or a view already taken sees. Their weighted mean is the raw
estimate and their spread its scale; the calibration (``agents.inspection.calibration``) makes
the value, the interval and the stop bound. The estimate reads only the cloud and the scans'
camera poses, so it runs beside any planner: the PPO policies have no estimate of their own.
"""

from __future__ import annotations

from collections.abc import Sequence
from statistics import NormalDist
from typing import TYPE_CHECKING, NamedTuple

import numpy as np

from agents.env.observation import p_object_centre
from agents.inspection.calibration import Calibration
from agents.inspection.stop import StopConfig, StopDecision, stop_decision

if TYPE_CHECKING:
    from agents.cell import Cell
    from agents.planning.shape_prior import ShapePrior

__all__ = [
    "CLOUD_REACH", "CoverageEstimate", "CoverageEstimator", "EstimateFeatures", "cloud_size",
]

# seen-voxel reach of the cloud-only evidence: 2 voxels (6-9 mm at 3 mm voxels) halves the bias of
# the prior's own 1 (its hypotheses lie 3-5 mm off a part they explain), measured on training parts
CLOUD_REACH = 2
# the confidence the calibration's stop_k is tuned for (<= 1-2 % premature stops per condition)
TUNED_CONFIDENCE = 0.98


class EstimateFeatures(NamedTuple):
    """What the hypotheses say of a cloud: the raw estimate [%], its spread over the hypotheses
    [percentage points], the best hypothesis' fit [mm] (NaN with no cloud), the scans, what the
    raw estimate rests on (``agents.inspection.calibration.EVIDENCE``), the cloud's size
    (``cloud_size``; NaN: unknown), the hypotheses' weight on a standing clamping (0-1: a
    standing part is read less surely, its hidden bore and ends vary most between parts) and
    the best hypothesis' share of the surface the taken views show that the cloud lacks
    (``ShapePrior.unexplained_share``, 0-1; NaN with "cloud" evidence: which surface the
    scans showed is not known)."""

    raw_pct: float
    spread_pct: float
    fit_mm: float
    scans: int
    evidence: str = "views"
    size: float = float("nan")
    standing: float = 0.0
    unexplained: float = float("nan")


def cloud_size(points: np.ndarray) -> float:
    """ln of the volume [m^3] of the cloud's box along its principal axes (of its nearest 95 %),
    each side the 2-98 % range of the points (a stray or flying point does not widen it), at
    least 1 mm.

    The raw estimate's bias follows the part's size: the library's neighbours of a part smaller
    than its own parts hold surface the part lacks, and the estimate reads high (measured on
    training parts outside the library: docs/results.md); the calibration corrects by it. NaN
    with fewer than 4 points."""
    pts = np.asarray(points, dtype=np.float64).reshape(-1, 3)
    if len(pts) < 4:
        return float("nan")
    rows = np.ascontiguousarray(pts.T)  # (3, M): partitions along contiguous rows are fast
    rows -= np.median(rows, axis=1)[:, None]
    distance = np.sqrt(np.einsum("ij,ij->j", rows, rows))
    (far,) = _quantiles(distance, (0.95,))
    inner = rows[:, distance <= far]  # strays would turn the axes
    _, axes = np.linalg.eigh(inner @ inner.T)
    lo, hi = _quantiles(axes.T @ rows, (0.02, 0.98))
    return float(np.log(np.maximum(hi - lo, 1e-3)).sum())


def _quantiles(x: np.ndarray, qs: tuple[float, ...]) -> list[np.ndarray]:
    """``np.quantile(x, q, axis=-1)`` for each ``q`` (its "linear" method: the same numbers)
    from one partition, without its per-call overhead: ``np.percentile`` was 0.2 ms of a
    0.5 ms ``cloud_size``."""
    n = x.shape[-1]
    below = [min(int(np.floor(q * (n - 1))), n - 1) for q in qs]
    part = np.partition(x, sorted({k for b in below for k in (b, min(b + 1, n - 1))}), axis=-1)
    out = []
    for q, b in zip(qs, below, strict=True):
        lo, hi, t = part[..., b], part[..., min(b + 1, n - 1)], q * (n - 1) - b
        out.append(hi - (hi - lo) * (1.0 - t) if t >= 0.5 else lo + (hi - lo) * t)
    return out


class CoverageEstimate(NamedTuple):
    """The estimated coverage of the part [%] on the coverable basis (what any view of the cell's
    sector can see), its interval, the stop rule's one-sided bound, and whether the library
    explains the part (``known``: its fit and the surface the views should have shown widen
    the interval less than twofold, see ``agents.inspection.calibration``)."""

    value_pct: float
    low_pct: float
    high_pct: float
    stop_low_pct: float
    scans: int
    known: bool
    fit_mm: float
    evidence: str = "views"
    basis: str = "coverable"
    unexplained: float = float("nan")

    def as_dict(self) -> dict[str, object]:
        """The JSON form the service and the ROS node answer with (rounded to 0.01 %)."""
        fit = round(float(self.fit_mm), 2) if np.isfinite(self.fit_mm) else None
        lacks = round(100.0 * self.unexplained, 2) if np.isfinite(self.unexplained) else None
        return {"value_pct": round(self.value_pct, 2), "low_pct": round(self.low_pct, 2),
                "high_pct": round(self.high_pct, 2), "basis": self.basis,
                "scans": self.scans, "known_shape": self.known,
                "evidence": self.evidence, "fit_mm": fit,
                "unexplained_pct": lacks}  # fmt: skip


class CoverageEstimator:
    """The coverage estimate and the stop rule for one prior and calibration.

    Args:
        prior: the shape prior whose hypotheses are the basis.
        calibration: its calibration (fitted for this prior).
        stop: the goal, the confidences and the scan cap.
    """

    def __init__(
        self, prior: ShapePrior, calibration: Calibration, stop: StopConfig | None = None
    ) -> None:
        self.prior, self.calibration = prior, calibration
        self.stop = stop or StopConfig()

    @classmethod
    def default(
        cls,
        stop: StopConfig | None = None,
        prior: ShapePrior | None = None,
        calibration: Calibration | None = None,
    ) -> CoverageEstimator:
        """The default prior (built into the cache at first use) with the shipped calibration."""
        if prior is None:
            from agents.planning.registry import DEFAULT_POLICY, resolve_planner_file
            from agents.planning.shape_prior import ShapePrior

            prior = ShapePrior.load(resolve_planner_file(DEFAULT_POLICY))
        return cls(prior, calibration or Calibration.load(), stop)

    def features(
        self,
        points_object: np.ndarray,
        scans: int,
        T_object_scans: Sequence[np.ndarray] = (),
        cell: Cell | None = None,
    ) -> EstimateFeatures:
        """The hypotheses' raw estimate of a cloud (see the module docstring).

        Args:
            points_object: (M, 3) the cumulative cloud in the object frame [m].
            scans: scans taken so far.
            T_object_scans: the scans' camera poses in the object frame, as far as known (with
                ``cell``, the views they match count as taken).
            cell: the station (for the candidates' camera positions).
        """
        cloud = np.asarray(points_object, dtype=np.float32).reshape(-1, 3)
        if scans < 1 or not len(cloud):
            return EstimateFeatures(0.0, 0.0, float("nan"), scans)
        hypotheses = self.prior.hypotheses(cloud)
        seen = None
        if cell is not None and len(T_object_scans) >= scans:
            # a calibration fitted before off-grid scans were ray cast reads them from the cloud
            rays = "rays" in self.calibration.fits
            seen = self.prior.scans_shown(hypotheses, cell, p_object_centre(cloud),
                                          T_object_scans, rays)  # fmt: skip
        unexplained = float("nan")
        if seen is not None:  # what each scan showed of each hypothesis is known
            shown, cast = seen
            own = self.prior.seen_fractions(hypotheses, cloud, shown)
            evidence = "rays" if cast else "views"
            # in the cloud-only reach: within it a part of the family lacks little
            unexplained = self.prior.unexplained_share(hypotheses[0], cloud, shown[0], CLOUD_REACH)
        else:  # a scan off the candidates, a prior without meshes: only what the cloud explains
            own = self.prior.seen_fractions(hypotheses, cloud, None, reach=CLOUD_REACH)
            evidence = "cloud"
        own = 100.0 * own
        w = np.array([h.weight for h in hypotheses])
        w = w / w.sum()
        raw = float(w @ own)
        spread = float(np.sqrt(w @ (own - raw) ** 2))
        standing = float(w @ [self.prior.pose_of(h) == "standing" for h in hypotheses])
        return EstimateFeatures(raw, spread, 1e3 * hypotheses[0].fit_m, scans, evidence,
                                cloud_size(cloud), standing, unexplained)  # fmt: skip

    def from_features(self, f: EstimateFeatures) -> CoverageEstimate:
        """The calibrated estimate of the features."""
        c = self.calibration
        if f.scans < 1 or not np.isfinite(f.fit_mm):
            return CoverageEstimate(0.0, 0.0, 0.0, 0.0, f.scans, True, f.fit_mm, f.evidence)
        fit = c.fits[f.evidence]
        value = c.value(f.evidence, f.raw_pct, f.spread_pct, f.fit_mm, f.scans, f.size)
        sigma = c.sigma(f.evidence, f.spread_pct, f.fit_mm, f.size, f.standing, f.unexplained)
        alpha = (1.0 - self.stop.interval) / 2.0
        low = float(np.clip(value + c.quantile(f.evidence, alpha) * sigma, 0.0, 100.0))
        high = float(np.clip(value + c.quantile(f.evidence, 1.0 - alpha) * sigma, 0.0, 100.0))
        stop_low = value - fit.stop_k * _confidence_scale(self.stop.confidence) * sigma
        return CoverageEstimate(value, min(low, value), max(high, value), stop_low, f.scans,
                                c.widening(f.fit_mm, f.unexplained, f.size) < 2.0, f.fit_mm,
                                f.evidence,
                                unexplained=f.unexplained)  # fmt: skip

    def estimate(
        self,
        points_object: np.ndarray,
        scans: int,
        T_object_scans: Sequence[np.ndarray] = (),
        cell: Cell | None = None,
    ) -> CoverageEstimate:
        """The calibrated estimate of a cloud (``features`` then ``from_features``)."""
        return self.from_features(self.features(points_object, scans, T_object_scans, cell))

    def done(self, estimate: CoverageEstimate) -> StopDecision:
        """The stop rule on an estimate (``agents.inspection.stop``)."""
        return stop_decision(estimate.scans, estimate.stop_low_pct, self.stop)


def _confidence_scale(confidence: float) -> float:
    """The stop bound's ``stop_k`` is tuned at ``TUNED_CONFIDENCE``; another confidence scales
    it by the ratio of the normal quantiles (0.95: x 0.80, 0.99: x 1.13)."""
    normal = NormalDist()
    return normal.inv_cdf(confidence) / normal.inv_cdf(TUNED_CONFIDENCE)
