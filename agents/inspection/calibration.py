"""The calibration that makes the coverage estimate's interval mean what it says.

The raw estimate (``agents.inspection.coverage``: the likely hypotheses' own coverage, weighted)
is biased where a part differs from its library neighbours, and its spread over the hypotheses is
a scale, not a probability. The calibration, fitted on the training parts' episodes
(``agents.evaluation.estimate_calibration``; never on the held-out parts it is reported on),
turns it into a value, an interval and a stop bound:

- value = coef . (1, raw, raw^2 / 100, spread, fit, scans, size) (least squares on every scan's
  truth; the fit clipped at ``fit_ref_mm``, so a foreign part's bad fit widens the interval
  instead of moving the value; the size, ``coverage.cloud_size``, clipped to the calibration
  parts' 2-98 % range, so a part larger or smaller than any of them is not extrapolated to),
- scale sigma = s0 + s1 x spread + s2 x max(0, size_ref - size) + s3 x standing (least squares
  of |residual|: a part smaller than the calibration parts' median, and a part the hypotheses
  say stands, are read less surely),
- interval = value + sigma x the residuals' normalised quantiles (split-conformal: the quantiles
  of (truth - value) / sigma on the calibration scans, the widest over the conditions, so that
  each condition's interval holds its level, not only the pooled one),
- stop bound = value - stop_k x sigma, stop_k the smallest that keeps premature stops at or
  below the target on every calibration condition (the stop is chosen where the estimate is
  high, so the marginal quantile alone would stop too early),
- the calibration parts are training parts outside the prior's library
  (``vpp-calibrate-estimate --skip``): on the library's own parts the hypotheses fit 4 mm, on any
  other part 6-7 mm, and a calibration on them was too sure of new parts,
- a part the library explains worse than usual (its best fit beyond ``fit_ref_mm``, the
  calibration parts' median) widens sigma by ``widen_per_mm`` per mm of excess fit: large and
  foreign parts alike, as the fit cannot tell them apart (both 7-12 mm), and the quantiles and
  the stop bound are fitted with the widened sigma,
- a part whose scans lack surface the best hypothesis says the taken views show (its
  ``unexplained`` share beyond ``unexplained_limit(size)``: the calibration scans' share
  grows with the part's size, so the limit is the share's line on the size raised by the 90 %
  quantile of its residuals) widens sigma by ``widen_per_unexplained`` per unit of excess
  share: this tells a part of another product from a large motor, which the fit cannot (a
  motor's library neighbour lies a few millimetres off, a pump's puts a motor's surface where
  the views saw none); the quantiles and the stop bound are fitted without this widening, so
  it only ever widens an interval and delays a stop.
"""

from __future__ import annotations

import json
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from agents.common.assets import asset_path
from motorgen.export import atomic_write

__all__ = ["CALIBRATION_FILE", "EVIDENCE", "Calibration", "Fit", "fit_calibration"]

CALIBRATION_FILE = "coverage_calibration.json"
# what the raw estimate rests on: "views" when every scan was taken from one of the prior's
# candidate views (what each hypothesis shows from them is rendered), "rays" when some scan was
# off them and what it showed of each hypothesis was ray cast on its mesh (another planner's
# views: calibrated apart, on those planners' episodes), "cloud" when that is not known (a prior
# without meshes, scans without poses: only which of a hypothesis' samples the cloud explains,
# noisier, so calibrated apart and wider)
EVIDENCE = ("views", "rays", "cloud")
# the quantile levels stored (interpolated between): wide enough for a 98 % interval
LEVELS = (0.005, 0.01, 0.02, 0.025, 0.05, 0.1, 0.25, 0.5, 0.75, 0.9, 0.95, 0.975, 0.98, 0.99,
          0.995)  # fmt: skip


@dataclass(frozen=True)
class Fit:
    """One evidence's calibration (see the module docstring for each number)."""

    coef: tuple[float, ...] = (0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0)
    s0: float = 5.0
    s1: float = 1.0
    s2: float = 0.0
    s3: float = 0.0
    z: tuple[float, ...] = (-2.6, -2.3, -2.1, -2.0, -1.6, -1.3, -0.7, 0.0, 0.7, 1.3, 1.6, 2.0,
                            2.1, 2.3, 2.6)  # fmt: skip
    stop_k: float = 2.0


@dataclass(frozen=True)
class Calibration:
    """Per evidence (``EVIDENCE``) its ``Fit``; the foreign-part widening; the calibration parts'
    sizes (``size_range``: 2-98 %, ``size_ref``: median; ln m^3); ``record`` says what it was
    fitted on (and the tuned model-free stops, ``fixed_n`` and ``change_pct``). A file written
    before the size was a regressor (six coefficients) reads as one without it; one without a
    ``rays`` fit (before off-grid scans were ray cast) has the estimate read them as before,
    from the cloud alone."""

    fits: dict[str, Fit] = field(default_factory=lambda: {e: Fit() for e in EVIDENCE})
    levels: tuple[float, ...] = LEVELS
    fit_ref_mm: float = 5.0
    widen_per_mm: float = 1.0
    unexplained_ref: float = 1.0
    unexplained_per_size: float = 0.0
    widen_per_unexplained: float = 0.0
    size_range: tuple[float, float] = (0.0, 0.0)
    size_ref: float = 0.0
    record: dict[str, Any] = field(default_factory=dict)

    def clipped_size(self, size: float) -> float:
        """``size`` within the calibration parts' range (unknown, NaN: their median)."""
        if not np.isfinite(size):
            return self.size_ref
        return float(np.clip(size, *self.size_range))

    def value(self, evidence: str, raw_pct: float, spread_pct: float, fit_mm: float,
              scans: int, size: float = float("nan")) -> float:  # fmt: skip
        """The calibrated estimate [%] of the features (clipped to 0..100)."""
        x = features(raw_pct, spread_pct, min(fit_mm, self.fit_ref_mm), scans,
                     self.clipped_size(size))  # fmt: skip
        coef = self.fits[evidence].coef
        return float(np.clip(np.dot(coef, x[: len(coef)]), 0.0, 100.0))

    def quantile(self, evidence: str, p: float) -> float:
        """The normalised residual's quantile at level ``p`` (interpolated, clamped)."""
        return float(np.interp(p, self.levels, self.fits[evidence].z))

    def unexplained_limit(self, size: float = float("nan")) -> float:
        """The unexplained share a part of the cloud's ``size`` may show before sigma widens:
        the calibration scans' share grows with the part's size (a larger motor's nominal-size
        neighbours leave more of what the views show unexplained), so the limit does too."""
        return self.unexplained_ref + self.unexplained_per_size * self.clipped_size(size)

    def widening(self, fit_mm: float, unexplained: float = float("nan"),
                 size: float = float("nan")) -> float:  # fmt: skip
        """The factor on sigma for a part fitted ``fit_mm`` whose views show ``unexplained``
        of the best hypothesis' surface missing (``EstimateFeatures``; 1 within
        ``fit_ref_mm`` and ``unexplained_limit(size)``, NaN: not known)."""
        by_views = _by_views(unexplained, self.unexplained_limit(size), self.widen_per_unexplained)
        return float(_by_fit(fit_mm, self.fit_ref_mm, self.widen_per_mm) * by_views)

    def sigma(self, evidence: str, spread_pct: float, fit_mm: float,
              size: float = float("nan"), standing: float = 0.0,
              unexplained: float = float("nan")) -> float:  # fmt: skip
        """The estimate's scale [percentage points]: wider for a part smaller than the
        calibration parts' median, for a standing part and for a part the library explains
        badly (``widening``)."""
        fit = self.fits[evidence]
        small = max(0.0, self.size_ref - self.clipped_size(size))
        scale = fit.s0 + fit.s1 * spread_pct + fit.s2 * small + fit.s3 * standing
        return scale * self.widening(fit_mm, unexplained, size)

    @classmethod
    def load(cls, path: str | Path | None = None) -> Calibration:
        """The shipped calibration (``assets/inspection``) or a file."""
        path = Path(path) if path is not None else asset_path("inspection", CALIBRATION_FILE)
        raw = json.loads(Path(path).read_text())
        fits = {e: Fit(**{**f, "z": tuple(f["z"]), "coef": tuple(f["coef"])})
                for e, f in raw.pop("fits").items()}  # fmt: skip
        sizes = tuple(raw.pop("size_range", (0.0, 0.0)))
        return cls(fits=fits, **{**raw, "levels": tuple(raw["levels"]), "size_range": sizes})

    def save(self, path: Path) -> None:
        atomic_write(path, (json.dumps(asdict(self), indent=1) + "\n").encode())


def _by_fit(fit_mm, fit_ref_mm: float, widen_per_mm: float) -> np.ndarray:
    """The fit's factor on sigma, of scalars or arrays (1 within ``fit_ref_mm`` or unknown)."""
    fit_mm = np.asarray(fit_mm, float)
    return 1.0 + widen_per_mm * np.where(
        np.isfinite(fit_mm), np.maximum(0.0, fit_mm - fit_ref_mm), 0.0)  # fmt: skip


def _by_views(unexplained, limit, widen_per_unexplained: float) -> np.ndarray:
    """The unexplained share's factor on sigma (1 within ``limit`` or unknown)."""
    unexplained = np.asarray(unexplained, float)
    return 1.0 + widen_per_unexplained * np.where(
        np.isfinite(unexplained), np.maximum(0.0, unexplained - limit), 0.0)  # fmt: skip


def _unexplained_limit(share: np.ndarray, size: np.ndarray, quantile: float) -> tuple[float, float]:
    """(intercept, slope) of the limit on the unexplained share over the (clipped) size: the
    share's least-squares line on the size, raised by the ``quantile`` of its residuals; a
    constant limit where the sizes do not vary. (1, 0): no share, no limit."""
    known = np.isfinite(share)
    share, size = share[known], size[known]
    if not len(share):
        return 1.0, 0.0
    if np.ptp(size) <= 1e-9:
        return float(np.quantile(share, quantile)), 0.0
    (a, b), *_ = np.linalg.lstsq(np.stack([np.ones_like(size), size], axis=1), share, rcond=None)
    return float(a + np.quantile(share - a - b * size, quantile)), float(b)


def _premature_rate(value, sigma, truth, episode, k: float, goal: float) -> float:
    """The share of episodes whose first scan with value - k sigma >= goal is below the goal."""
    stops = premature = 0
    for e in np.unique(episode):
        at = np.flatnonzero((episode == e) & (value - k * sigma >= goal))
        if len(at):
            stops += 1
            premature += bool(truth[at[0]] < goal)
    n = len(np.unique(episode))
    return premature / max(n, 1) if stops else 0.0


def features(raw_pct, spread_pct, fit_mm, scans, size) -> np.ndarray:
    """The regressors of the calibrated value (scalars or arrays)."""
    one = np.ones_like(np.asarray(raw_pct, dtype=float))
    return np.stack([one, raw_pct * one, raw_pct**2 / 100.0 * one, spread_pct * one,
                     fit_mm * one, scans * one, size * one])  # fmt: skip


def _group_quantiles(normalised: np.ndarray, group: np.ndarray) -> np.ndarray:
    """The normalised residuals' quantiles at ``LEVELS`` that hold for every group: below the
    median the lowest of the groups' quantiles, above it the highest (each condition's interval
    covers at least its level on the calibration parts, not only all of them together: pooled,
    the damaged and mixed parts' 90 % intervals held 82-83 % of their scans)."""
    levels = np.asarray(LEVELS)
    pooled = np.quantile(normalised, levels)
    per = np.array([np.quantile(normalised[group == g], levels) for g in np.unique(group)
                    if (group == g).sum() >= 20])  # fmt: skip
    if not len(per):
        return pooled
    return np.where(levels < 0.5, np.minimum(pooled, per.min(axis=0)),
                    np.where(levels > 0.5, np.maximum(pooled, per.max(axis=0)), pooled))


def _fit_one(
    x: np.ndarray, scale: np.ndarray, widen: np.ndarray, truth: np.ndarray,
    episode: np.ndarray, group: np.ndarray, goal_pct: float, premature_target: float,
) -> Fit:  # fmt: skip
    """One evidence's fit; ``scale``: (n, 4) the regressors of sigma (1, spread, small,
    standing)."""
    coef, *_ = np.linalg.lstsq(x.T, truth, rcond=None)
    value = np.clip(coef @ x, 0.0, 100.0)
    residual = truth - value
    s, *_ = np.linalg.lstsq(scale, np.abs(residual), rcond=None)
    s0, s1, s2, s3 = max(float(s[0]), 0.5), *(max(float(v), 0.0) for v in s[1:])
    sigma = scale @ (s0, s1, s2, s3) * widen
    z = _group_quantiles(residual / sigma, group)
    stop_k = 0.0
    for k in np.arange(0.0, 8.0, 0.05):
        worst = max(
            _premature_rate(value[in_g], sigma[in_g], truth[in_g], episode[in_g], k, goal_pct)
            for in_g in (group == g for g in np.unique(group))
        )
        stop_k = float(k)
        if worst <= premature_target:
            break
    return Fit(tuple(float(c) for c in coef), s0, s1, s2, s3, tuple(float(v) for v in z),
               round(stop_k, 2))  # fmt: skip


def fit_calibration(
    samples: dict[str, np.ndarray],
    goal_pct: float = 90.0,
    premature_target: float = 0.01,
    widen_per_mm: float = 0.1,
    fit_ref_quantile: float = 0.5,
    widen_per_unexplained: float = 25.0,
    unexplained_ref_quantile: float = 0.9,
    record: dict[str, Any] | None = None,
) -> Calibration:
    """Fit a calibration on calibration scans (see the module docstring).

    Args:
        samples: equal-length arrays, one entry per scan (scans >= 1): ``raw`` and ``spread``
            [%], ``fit_mm``, ``truth`` [%], ``evidence`` (``EVIDENCE``), ``episode`` (an id per
            episode, in scan order within it), ``group`` (its condition) and, optionally,
            ``size`` (``coverage.cloud_size``; without it the size has no part) and
            ``standing`` (the hypotheses' weight on standing clampings; without it 0) and
            ``unexplained`` (``EstimateFeatures.unexplained``, NaN where not known; without
            it the views' unexplained surface widens nothing) and ``primary`` (False on a
            second reading of a scan already in the samples; without it all are first).
        goal_pct: the goal the stop bound is tuned for.
        premature_target: the largest premature-stop share allowed on any group.
        widen_per_mm: sigma's growth per mm of fit beyond ``fit_ref_quantile`` of the
            calibration parts' fits (tuned on foreign validation parts: ``docs/results.md``).
        fit_ref_quantile: the quantile of the calibration fits beyond which sigma widens (and
            at which the value's fit regressor is clipped).
        widen_per_unexplained, unexplained_ref_quantile: sigma's growth per unit of the
            views' unexplained share beyond its limit: the share's line on the size raised by
            that quantile of the calibration scans' residuals (tuned, with ``widen_per_mm``, on
            training and foreign validation parts: ``docs/results.md``).
        record: what it was fitted on (kept in the file).
    """
    raw, spread, truth = (np.asarray(samples[k], dtype=float) for k in ("raw", "spread", "truth"))
    fit_mm, scans = np.asarray(samples["fit_mm"], float), np.asarray(samples["scan"], float)
    episode, group = np.asarray(samples["episode"]), np.asarray(samples["group"])
    evidence = np.asarray(samples["evidence"])
    # a scan read twice (an off-grid scan's "rays" reading and, for priors without meshes, its
    # "cloud" one) counts once in what is pooled over all scans
    primary = np.asarray(samples.get("primary", np.ones(len(raw), dtype=bool)), dtype=bool)
    fit_ref_mm = float(np.quantile(fit_mm[primary & np.isfinite(fit_mm)], fit_ref_quantile))
    size = np.asarray(samples.get("size", np.full(len(raw), np.nan)), dtype=float)
    known = size[primary & np.isfinite(size)]
    size_range, size_ref = (0.0, 0.0), 0.0
    if len(known) >= 10:
        lo, ref, hi = np.quantile(known, [0.02, 0.5, 0.98])
        size_range, size_ref = (float(lo), float(hi)), float(ref)
    size = np.clip(np.where(np.isfinite(size), size, size_ref), *size_range)
    x = features(raw, spread, np.minimum(fit_mm, fit_ref_mm), scans, size)
    standing = np.asarray(samples.get("standing", np.zeros(len(raw))), dtype=float)
    scale = np.stack([np.ones_like(spread), spread, np.maximum(0.0, size_ref - size), standing],
                     axis=1)  # fmt: skip
    unexplained = np.asarray(samples.get("unexplained", np.full(len(raw), np.nan)), float)
    # the limit is the rendered views' (what it was chosen on, docs/results.md): the ray-cast
    # scans' shares follow it (calibration scans: median 0.25 | 0.26, 90 % 0.53 | 0.53)
    rendered = primary & (evidence == "views")
    unexplained_ref, per_size = _unexplained_limit(unexplained[rendered], size[rendered],
                                                   unexplained_ref_quantile)  # fmt: skip
    if not np.isfinite(unexplained).any():
        widen_per_unexplained = 0.0
    # the quantiles and the stop bound are fitted with the fit's widening only: the unexplained
    # share may only add caution where it is beyond its limit, never make every other stop
    # bolder (fitted with it, stop_k fell from 2.35 to 1.65 and held-out parts played with
    # other seeds stopped early: docs/results.md)
    widen = _by_fit(fit_mm, fit_ref_mm, widen_per_mm)
    fits = {}
    for name in EVIDENCE:
        at = evidence == name
        if at.sum() < 10:
            raise ValueError(f"{int(at.sum())} calibration scans of evidence {name!r}: need >= 10")
        fits[name] = _fit_one(x[:, at], scale[at], widen[at], truth[at], episode[at], group[at],
                              goal_pct, premature_target)  # fmt: skip
    return Calibration(fits=fits, levels=LEVELS, fit_ref_mm=fit_ref_mm,
                       widen_per_mm=widen_per_mm, unexplained_ref=unexplained_ref,
                       unexplained_per_size=per_size,
                       widen_per_unexplained=widen_per_unexplained, size_range=size_range,
                       size_ref=size_ref, record=dict(record or {}))  # fmt: skip
