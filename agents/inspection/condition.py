"""The condition report of a returned part, from its scans alone: what is missing, broken or
attached, component by component, and what was never seen.

How: the shape prior says how the part lies (its best clampings); intact references of the
family are aligned to the cloud in those clampings (``alignment``); the best few give, per
component, what the scans show where the reference has surface (``evidence``); a fitted model
turns the evidence into each condition tag's probability (``condition_model``). A component the
views taken could not see is ``unseen``: nothing is said of it, present or missing.

The report's vocabulary is the generator's manifest (``missing:solenoid``, ``broken:flange``,
``attachment:cable``, ...), so a report can be scored against a part's manifest directly.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING, Any, NamedTuple

import numpy as np

from agents.common.frames import rot_z
from agents.inspection.alignment import AlignConfig, Alignment, align
from agents.inspection.condition_model import COMPONENT_FEATURES, ConditionModel
from agents.inspection.evidence import (
    ComponentEvidence,
    EvidenceConfig,
    Unexplained,
    component_evidence,
)
from agents.inspection.references import ReferenceAtlas
from agents.scanner import CameraModel
from motorgen.conditions import MISSING_WITH
from motorgen.spec import COMPONENTS

if TYPE_CHECKING:
    from agents.planning.shape_prior import ShapePrior

__all__ = [
    "EVIDENCE_VERSION",
    "STATES",
    "ComponentState",
    "ConditionEstimator",
    "ConditionReport",
    "Deviation",
    "clamping_rotations",
    "decide_states",
    "decide_tags",
    "evidence_features",
]

STATES = ("present", "missing", "damaged", "unseen")
# the evidence's features change with this number: a model is fitted on one version's features
EVIDENCE_VERSION = 7
# which tags make a component missing or damaged
_MISSING = {c: f"missing:{c}" for c in ("solenoid", "pinion", "terminals", "through_bolts", "ear")}
_DAMAGED = {"flange": ("broken:flange",), "ear": ("broken:ear",), "nose": ("broken:nose",),
            "housing": ("dent", "gouge")}  # fmt: skip
# component -> the one it goes missing with (``motorgen.conditions.MISSING_WITH``)
_GOES_WITH = {c: carrier for carrier, gone in MISSING_WITH.items() for c in gone}
# where unexplained material counts towards which attachment: a cable stub hangs from a main
# terminal, a bracket is strapped across the end cap under a through-bolt head
_ZONES = {"terminal": ("terminals", "solenoid"),
          "rear": ("end_cap", "through_bolts", "housing")}  # fmt: skip
_ATTACHMENT_ZONE = {"attachment:cable": "terminal", "attachment:bracket": "rear"}
# a cluster smaller than this is surface noise or a reference's missing detail, not material
_MIN_CLUSTER_POINTS = 8
# (x, y, z) -> (-z, y, x): the motor's axis turned onto +z (``agents.env.placement``)
_R_STANDING = np.array([[0.0, 0.0, -1.0], [0.0, 1.0, 0.0], [1.0, 0.0, 0.0]])


class ComponentState(NamedTuple):
    """One component's state, its confidence (the probability of the state's tag, or of none of
    its tags for ``present``) and where it is (object frame [m])."""

    component: str
    state: str
    confidence: float
    looked: float
    centre_object_m: tuple[float, float, float]


class Deviation(NamedTuple):
    """A region where the part differs from the family: material no reference has
    (``attachment``) or surface a reference has that the scans show empty (``missing``)."""

    kind: str
    tag: str | None
    centre_object_m: tuple[float, float, float]
    size_mm: float
    points: int
    at_component: str


class ConditionReport(NamedTuple):
    """What the scans say of the part (see the module docstring).

    Attributes:
        tags: the condition tags said, in the manifest's vocabulary.
        probabilities: every tag's probability.
        components: each component's state.
        deviations: where the part differs, in the object frame.
        reference: the intact reference it was compared with, its scale and fit [mm].
        scans: scans the report rests on.
    """

    tags: list[str]
    probabilities: dict[str, float]
    components: list[ComponentState]
    deviations: list[Deviation]
    reference: dict[str, Any]
    scans: int

    def states(self) -> dict[str, str]:
        """component -> state."""
        return {c.component: c.state for c in self.components}

    def as_dict(self) -> dict[str, Any]:
        """The JSON form the service and the evaluation write (rounded)."""

        def xyz(v: Sequence[float]) -> list[float]:
            return [round(float(a), 5) for a in v]

        return {
            "tags": list(self.tags),
            "probabilities": {t: round(p, 4) for t, p in self.probabilities.items()},
            "components": [{"component": c.component, "state": c.state,
                            "confidence": round(c.confidence, 4), "looked": round(c.looked, 3),
                            "centre_object_m": xyz(c.centre_object_m)}
                           for c in self.components],
            "deviations": [{"kind": d.kind, "tag": d.tag, "centre_object_m": xyz(d.centre_object_m),
                            "size_mm": round(d.size_mm, 1), "points": d.points,
                            "at_component": d.at_component} for d in self.deviations],
            "reference": self.reference,
            "scans": self.scans,
        }  # fmt: skip


def clamping_rotations(prior: ShapePrior, cloud: np.ndarray, n: int = 3) -> list[np.ndarray]:
    """Up to ``n`` distinct rotations (object frame -> motorgen's frame) of the prior's best
    clampings of the cloud."""
    out: list[np.ndarray] = []
    for h in prior.hypotheses(np.asarray(cloud, dtype=np.float32)):
        _, pose, sub_yaw = prior.sets[h.index]
        R = rot_z(sub_yaw + h.steps * prior.step_deg)[:3, :3]
        R = R @ _R_STANDING if pose == "standing" else R
        if not any(np.allclose(R, q, atol=1e-6) for q in out):
            out.append(R)
        if len(out) >= n:
            break
    return [R.T for R in out]


def evidence_features(
    per_reference: Sequence[tuple[Alignment, list[ComponentEvidence], list[Unexplained]]],
) -> dict[str, float]:
    """The named features the condition model reads (``condition_model.TAG_FEATURES``): per
    component, the evidence of the aligned reference that explains it best; per attachment
    zone, the largest and the total unexplained material that no aligned reference explains, and
    how far out it stands."""
    values: dict[str, float] = {"residual_mm": 1e3 * per_reference[0][0].residual_m}
    by_component: dict[str, list[ComponentEvidence]] = {name: [] for name in COMPONENTS}
    for _, evidence, _ in per_reference:
        for e in evidence:
            by_component[e.component].append(e)
    for name, found in by_component.items():
        if not found:
            values.update({f"{name}.{f}": 0.0 for f in COMPONENT_FEATURES})
            continue
        best = max(found, key=lambda e: (e.explained_near, e.explained_far))
        values.update({f"{name}.looked": best.looked, f"{name}.near": best.explained_near,
                       f"{name}.far": best.explained_far, f"{name}.sunk_mm": best.sunk_mm,
                       f"{name}.distal_near": max(e.distal_near for e in found),
                       f"{name}.distal_sunk_mm": min(e.distal_sunk_mm for e in found),
                       f"{name}.shift_mm": best.shift_mm,
                       f"{name}.reach_mm": max(e.reach_mm for e in found)})  # fmt: skip
    for name in ("flange", "nose"):  # a gap every aligned reference's surface shows
        values[f"{name}.sector_gap"] = min((e.sector_gap for e in by_component[name]), default=0.0)
    for name in ("housing", "solenoid"):  # a pit every aligned reference's surface shows
        found = by_component[name]
        deepest = min(found, key=lambda e: e.pit_mm, default=None)
        values[f"{name}.pit_mm"] = deepest.pit_mm if deepest else 0.0
        values[f"{name}.pit_points"] = float(deepest.pit_points) if deepest else 0.0
    for zone, components in _ZONES.items():
        per_ref = []
        for _, _, unexplained in per_reference:
            mine = [
                u
                for u in unexplained
                if u.at_component in components and u.points >= _MIN_CLUSTER_POINTS
            ]
            per_ref.append((max((u.points for u in mine), default=0),
                            sum(u.points for u in mine),
                            max((u.out_mm for u in mine), default=0.0)))  # fmt: skip
        values[f"unexplained.{zone}_max"] = float(min(m for m, _, _ in per_ref))
        values[f"unexplained.{zone}_sum"] = float(min(s for _, s, _ in per_ref))
        values[f"unexplained.{zone}_out_mm"] = float(min(o for _, _, o in per_ref))
    return values


class ConditionEstimator:
    """Condition reports from clouds (see the module docstring).

    Args:
        prior: the shape prior (how the part lies).
        model: the fitted condition model.
        atlas: the intact references (default: built into the user cache at first use).
        camera: the scanner model (what the views taken could see).
        references: aligned references the per-component evidence takes the best of.
    """

    def __init__(
        self,
        prior: ShapePrior,
        model: ConditionModel,
        atlas: ReferenceAtlas | None = None,
        camera: CameraModel | None = None,
        references: int = 3,
        align_config: AlignConfig | None = None,
        evidence_config: EvidenceConfig | None = None,
    ) -> None:
        self.prior, self.model = prior, model
        self.atlas = atlas or ReferenceAtlas.default()
        self.camera = camera or CameraModel.load()
        self.references = references
        self.align_config = align_config or AlignConfig()
        self.evidence_config = evidence_config or EvidenceConfig()

    @classmethod
    def default(
        cls, prior: ShapePrior | None = None, model: ConditionModel | None = None
    ) -> ConditionEstimator:
        """The default prior (or ``prior``) with the shipped condition model (or ``model``)."""
        if prior is None:
            from agents.planning.registry import DEFAULT_POLICY, resolve_planner_file
            from agents.planning.shape_prior import ShapePrior

            prior = ShapePrior.load(resolve_planner_file(DEFAULT_POLICY))
        return cls(prior, model or ConditionModel.load())

    def evidence(
        self, points_object: np.ndarray, T_object_scans: Sequence[np.ndarray]
    ) -> tuple[list[tuple[Alignment, list[ComponentEvidence], list[Unexplained]]], dict]:
        """The aligned references' evidence and the model's features of a cloud."""
        cloud = np.asarray(points_object, dtype=np.float64).reshape(-1, 3)
        rotations = clamping_rotations(self.prior, cloud)
        alignments = align(self.atlas, cloud, rotations, self.align_config)[: self.references]
        per_reference = []
        for a in alignments:
            reference = self.atlas.references[a.reference]
            ev, un = component_evidence(
                reference, a, cloud, T_object_scans, self.camera, self.evidence_config
            )
            per_reference.append((a, ev, un))
        return per_reference, evidence_features(per_reference)

    def report(
        self, points_object: np.ndarray, T_object_scans: Sequence[np.ndarray]
    ) -> ConditionReport:
        """The condition report of a cloud and the scans' camera poses (object frame).

        Raises:
            ValueError: the cloud has fewer than 20 points (nothing to compare).
        """
        cloud = np.asarray(points_object, dtype=np.float64).reshape(-1, 3)
        if len(cloud) < 20:
            raise ValueError(f"a condition report needs a scanned cloud; this one has "
                             f"{len(cloud)} points")  # fmt: skip
        per_reference, values = self.evidence(cloud, T_object_scans)
        return self.decide(per_reference, values, len(T_object_scans))

    def decide(
        self,
        per_reference: Sequence[tuple[Alignment, list[ComponentEvidence], list[Unexplained]]],
        values: dict[str, float],
        scans: int,
    ) -> ConditionReport:
        """The report from the evidence (``evidence``)."""
        tags, states, probabilities = decide_states(values, self.model)
        centres = {e.component: e.centre_object_m for e in per_reference[0][1]}
        components = [ComponentState(name, state, confidence, values[f"{name}.looked"],
                                     centres.get(name, (0.0, 0.0, 0.0)))
                      for name, (state, confidence) in states.items()]  # fmt: skip
        deviations = []
        for tag, zone in _ATTACHMENT_ZONE.items():
            clusters = [u for u in per_reference[0][2] if u.at_component in _ZONES[zone]
                        and u.points >= _MIN_CLUSTER_POINTS]  # fmt: skip
            if tag in tags and clusters:
                u = clusters[0]
                deviations.append(Deviation("attachment", tag, u.centre_object_m, u.extent_mm,
                                            u.points, u.at_component))  # fmt: skip
        for c in components:
            if c.state == "missing":
                deviations.append(Deviation("missing", _MISSING[c.component], c.centre_object_m,
                                            0.0, 0, c.component))  # fmt: skip
        a = per_reference[0][0]
        reference = {"name": self.atlas.references[a.reference].name,
                     "scale": round(1.0 / a.scale, 4),
                     "fit_mm": round(1e3 * a.residual_m, 2),
                     "reliable": self.model.reliable(values)}  # fmt: skip
        return ConditionReport(tags, probabilities, components, deviations, reference, scans)


def decide_states(
    values: dict[str, float], model: ConditionModel
) -> tuple[list[str], dict[str, tuple[str, float]], dict[str, float]]:
    """The tags said, each component's (state, confidence) and every tag's probability, from
    the evidence features: a component looked at too little is ``unseen`` and none of its tags
    is said; otherwise ``missing`` over ``damaged`` over ``present``; the terminals are
    ``missing`` with the solenoid they sit on. From an unreliable fit
    (``ConditionModel.reliable``) nothing is said and every component is ``unseen``."""
    probabilities = {t: m.probability(values) for t, m in model.tags.items()}
    tags: list[str] = []
    states: dict[str, tuple[str, float]] = {}
    reliable = model.reliable(values)
    for name in COMPONENTS:
        looked = values[f"{name}.looked"]
        mine = [t for t in (_MISSING.get(name), *_DAMAGED.get(name, ())) if t in model.tags]
        if not reliable:  # no reference fits the part well enough to read its components
            states[name] = ("unseen", 0.0)
            continue
        carrier = _GOES_WITH.get(name)
        if carrier is not None and states[carrier][0] == "missing" and _MISSING[name] in model.tags:
            # a part said to miss its solenoid misses the terminals on its cap too
            states[name] = ("missing", states[carrier][1])
            tags.append(_MISSING[name])
            continue
        if looked < model.min_looked:
            states[name] = ("unseen", 1.0 - looked)
            continue
        said = [t for t in mine if probabilities[t] >= model.tags[t].threshold]
        state, confidence = "present", 1.0 - max((probabilities[t] for t in mine), default=0.0)
        if _MISSING.get(name) in said:
            state, confidence = "missing", probabilities[_MISSING[name]]
        elif said:
            state, confidence = "damaged", max(probabilities[t] for t in said)
        tags.extend(said)
        states[name] = (state, confidence)
    tags.extend(t for t in _ATTACHMENT_ZONE if t in model.tags and reliable
                and probabilities[t] >= model.tags[t].threshold)  # fmt: skip
    order = {t: i for i, t in enumerate(model.tags)}
    return sorted(set(tags), key=order.__getitem__), states, probabilities


def decide_tags(values: dict[str, float], model: ConditionModel) -> list[str]:
    """The tags a report of this evidence says (``decide_states``)."""
    return decide_states(values, model)[0]
