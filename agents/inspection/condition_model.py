"""The condition model: per condition tag, a logistic regression on the evidence it depends on.

Why a fitted model and not fixed thresholds: what "explained" means for a component depends on
how far the family's members differ from the references there (the terminals move with the
solenoid's parameters, the bolt heads are a few millimetres tall), so each tag's weights and its
decision threshold are learnt from training parts' stopped episodes with the manifest's tags
(``vpp-fit-condition``), and reported on held-out parts. The threshold is the lowest whose
cross-validated precision on the training episodes reaches the target (0.95 by default), so the
report errs towards saying less rather than raising false alarms.

File: ``assets/inspection/condition_model.json`` (JSON only, no code runs on load).
"""

from __future__ import annotations

import json
from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from agents.common.assets import asset_path
from motorgen.export import atomic_write

__all__ = [
    "COMPONENT_FEATURES",
    "PRECISION_TARGETS",
    "TAG_FEATURES",
    "ConditionModel",
    "TagModel",
    "fit_tag",
    "precision_target",
]

COMPONENT_FEATURES = ("looked", "near", "far", "sunk_mm", "distal_near", "distal_sunk_mm",
                      "shift_mm", "reach_mm")  # fmt: skip


def _of(component: str) -> tuple[str, ...]:
    return tuple(f"{component}.{f}" for f in COMPONENT_FEATURES)


_GLOBAL = ("residual_mm",)
_PITS = ("housing.pit_mm", "housing.pit_points", "solenoid.pit_mm", "solenoid.pit_points")
# the precision each tag's threshold is chosen for: the condition report's targets (missing
# components 95 %, broken features and attachments 90 %, dents and gouges 80 %)
PRECISION_TARGETS: dict[str, float] = {"missing": 0.95, "broken": 0.90, "attachment": 0.90,
                                       "dent": 0.80, "gouge": 0.80}  # fmt: skip


def precision_target(tag: str) -> float:
    """The precision a tag's threshold is chosen for (``PRECISION_TARGETS`` by its kind)."""
    return PRECISION_TARGETS[tag.split(":")[0]]


# the evidence each tag reads (names of ``agents.inspection.condition.evidence_features``)
TAG_FEATURES: dict[str, tuple[str, ...]] = {
    "missing:solenoid": (*_of("solenoid"), *_GLOBAL),
    "missing:pinion": (*_of("pinion"), *_of("nose"), *_GLOBAL),
    "missing:terminals": (*_of("terminals"), *_of("solenoid"), *_GLOBAL),
    "missing:through_bolts": (*_of("through_bolts"), *_of("end_cap"), *_GLOBAL),
    "missing:ear": (*_of("ear"), *_GLOBAL),
    "broken:flange": (*_of("flange"), "flange.sector_gap", *_GLOBAL),
    "broken:ear": (*_of("ear"), *_GLOBAL),
    "broken:nose": (*_of("nose"), "nose.sector_gap", *_GLOBAL),
    "dent": (*_PITS, *_of("housing"), *_of("solenoid"), *_GLOBAL),
    "gouge": (*_PITS, *_of("housing"), *_of("solenoid"), *_GLOBAL),
    "attachment:bracket": ("unexplained.rear_max", "unexplained.rear_sum",
                           "unexplained.rear_out_mm", *_GLOBAL),
    "attachment:cable": ("unexplained.terminal_max", "unexplained.terminal_sum",
                         "unexplained.terminal_out_mm", *_GLOBAL),
}


@dataclass(frozen=True)
class TagModel:
    """One tag's logistic regression on standardised features and its decision threshold. Each
    feature is first clipped to its training 2-98 % range (``low``, ``high``): a failed fit's
    extreme evidence must not weigh as the strongest."""

    features: tuple[str, ...]
    mean: tuple[float, ...]
    std: tuple[float, ...]
    coef: tuple[float, ...]
    intercept: float
    threshold: float
    fitted_on: dict[str, Any] = field(default_factory=dict)
    low: tuple[float, ...] = ()
    high: tuple[float, ...] = ()

    def probability(self, values: Mapping[str, float]) -> float:
        x = np.array([values[f] for f in self.features], dtype=np.float64)
        if self.low:
            x = np.clip(x, self.low, self.high)
        z = (x - self.mean) / self.std
        return float(1.0 / (1.0 + np.exp(-(z @ np.asarray(self.coef) + self.intercept))))


def _logistic(X: np.ndarray, y: np.ndarray, l2: float = 1.0, steps: int = 50) -> np.ndarray:
    """Weights (intercept last) of an L2-regularised logistic regression, by Newton's method."""
    A = np.hstack([X, np.ones((len(X), 1))])
    w = np.zeros(A.shape[1])
    reg = np.full(A.shape[1], l2)
    reg[-1] = 1e-6
    for _ in range(steps):
        p = 1.0 / (1.0 + np.exp(-np.clip(A @ w, -30, 30)))
        grad = A.T @ (p - y) + reg * w
        H = (A * (p * (1 - p))[:, None]).T @ A + np.diag(reg)
        step = np.linalg.solve(H, grad)
        w -= step
        if np.abs(step).max() < 1e-8:
            break
    return w


def _pick_threshold(p: np.ndarray, y: np.ndarray, precision: float, min_hits: int = 3) -> float:
    """The lowest threshold whose precision on (p, y) reaches ``precision`` with at least
    ``min_hits`` true positives said (a tag is rare: its probabilities rarely pass 0.5, so no
    fixed floor)."""
    for t in np.unique(p):
        said = p >= t
        if y[said].sum() < min_hits:
            break
        if y[said].mean() >= precision:
            return float(t)
    return 1.0  # nothing reaches it: the tag is never said (an unmet target, not a false alarm)


def _auc(values: np.ndarray, y: np.ndarray) -> float:
    """How well one feature orders the positives apart (either way): max(AUC, 1 - AUC)."""
    rank = np.argsort(np.argsort(values, kind="stable"), kind="stable") + 1.0
    n1, n0 = y.sum(), len(y) - y.sum()
    auc = (rank[y == 1].sum() - n1 * (n1 + 1) / 2) / max(n1 * n0, 1.0)
    return float(max(auc, 1.0 - auc))


def fit_tag(
    rows: Sequence[Mapping[str, float]],
    labels: Sequence[bool],
    features: Sequence[str],
    precision: float = 0.95,
    folds: int = 5,
    select: int | None = None,
) -> tuple[TagModel, dict[str, float]]:
    """Fit one tag on training episodes: on ``features`` (or the ``select`` of them that order
    its episodes best on their own; all gave the best cross-validated recall on the training
    parts), the threshold from ``folds``-fold cross-validated probabilities (episode order
    folds), the weights from all.

    Returns:
        The model and its cross-validated precision and recall at its threshold.
    """
    y = np.asarray(labels, dtype=np.float64)
    if select is not None and len(features) > select and 0 < y.sum() < len(y):
        scores = [_auc(np.array([r[f] for r in rows], dtype=np.float64), y) for f in features]
        features = [features[i] for i in np.argsort(scores, kind="stable")[::-1][:select]]
    X = np.array([[r[f] for f in features] for r in rows], dtype=np.float64)
    low, high = np.percentile(X, (2.0, 98.0), axis=0)
    X = np.clip(X, low, high)
    mean, std = X.mean(0), X.std(0) + 1e-9
    Z = (X - mean) / std
    p = np.zeros(len(y))
    fold = np.arange(len(y)) % folds
    for k in range(folds):
        train = fold != k
        if y[train].min() == y[train].max():
            p[~train] = y[train].mean()
            continue
        w = _logistic(Z[train], y[train])
        p[~train] = 1.0 / (1.0 + np.exp(-(Z[~train] @ w[:-1] + w[-1])))
    threshold = _pick_threshold(p, y, precision)
    w = _logistic(Z, y) if 0 < y.sum() < len(y) else np.zeros(Z.shape[1] + 1)
    said = p >= threshold
    cv = {"positives": int(y.sum()), "episodes": len(y),
          "precision": float(y[said].mean()) if said.any() else float("nan"),
          "recall": float(said[y == 1].mean()) if y.sum() else float("nan")}  # fmt: skip
    model = TagModel(tuple(features), tuple(mean.tolist()), tuple(std.tolist()),
                     tuple(w[:-1].tolist()), float(w[-1]), threshold, cv,
                     tuple(low.tolist()), tuple(high.tolist()))  # fmt: skip
    return model, cv


@dataclass(frozen=True)
class ConditionModel:
    """Every tag's model; the share of a component's surface the views must have looked at for
    its state to be anything but ``unseen``; and when the references' fit is too poor to read
    anything from (``reliable``).

    Attributes:
        max_residual_mm, min_housing_near, min_end_cap_near: a fit is reliable when its trimmed
            residual is at most this and the yoke's and the end cap's looked-at surface is
            explained at least this much (a part standing on its end cap is nearly round about
            its axis: a fit turned or flipped on it leaves them unexplained); otherwise nothing
            is said and every component is ``unseen``.
    """

    tags: dict[str, TagModel]
    min_looked: float = 0.15
    record: dict[str, Any] = field(default_factory=dict)
    max_residual_mm: float = 3.0
    min_housing_near: float = 0.8
    min_end_cap_near: float = 0.6

    def reliable(self, values: Mapping[str, float]) -> bool:
        """Whether the evidence comes from a fit good enough to report on."""
        end_cap_seen = values["end_cap.looked"] >= self.min_looked
        end_cap_ok = not end_cap_seen or values["end_cap.near"] >= self.min_end_cap_near
        fit_ok = values["residual_mm"] <= self.max_residual_mm
        return fit_ok and values["housing.near"] >= self.min_housing_near and end_cap_ok

    def component_of(self, tag: str) -> str | None:
        """The component whose looked-at surface a tag's evidence needs (None: attachments)."""
        kind, _, name = tag.partition(":")
        return {"dent": "housing", "gouge": "housing"}.get(tag, name if kind in (
            "missing", "broken") else None)  # fmt: skip

    @classmethod
    def load(cls, path: str | Path | None = None) -> ConditionModel:
        """Read a model file (default: the shipped one).

        Raises:
            ValueError: the file is not a condition model.
        """
        path = Path(path) if path is not None else asset_path("inspection/condition_model.json")
        try:
            raw = json.loads(path.read_text())
            tags = {t: TagModel(**{**m, **{k: tuple(m.get(k, ())) for k in (
                        "features", "mean", "std", "coef", "low", "high")}})
                    for t, m in raw["tags"].items()}  # fmt: skip
            gate = {k: float(raw[k]) for k in ("max_residual_mm", "min_housing_near",
                                               "min_end_cap_near") if k in raw}  # fmt: skip
            return cls(tags, float(raw["min_looked"]), dict(raw.get("record", {})), **gate)
        except (OSError, KeyError, TypeError, ValueError) as exc:
            raise ValueError(f"{path}: not a condition model ({exc})") from exc

    def save(self, path: Path) -> None:
        record = {"tags": {t: asdict(m) for t, m in self.tags.items()},
                  "min_looked": self.min_looked, "max_residual_mm": self.max_residual_mm,
                  "min_housing_near": self.min_housing_near,
                  "min_end_cap_near": self.min_end_cap_near, "record": self.record}  # fmt: skip
        atomic_write(Path(path), json.dumps(record, indent=1).encode())
