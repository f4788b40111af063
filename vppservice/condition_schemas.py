"""The HTTP contract of the condition report (``GET /sessions/{id}/condition``), pydantic v2.

The vocabulary is the generator's manifest (``agents.inspection.condition``); field names are the
cell controller's contract, as in ``vppservice.schemas``.
"""

from __future__ import annotations

from typing import Literal

from pydantic import BaseModel, ConfigDict, Field

__all__ = ["ComponentStateOut", "ConditionOut", "DeviationOut"]


class ComponentStateOut(BaseModel):
    """One component's state."""

    component: str = Field(description="housing, end_cap, flange, nose, pinion, solenoid, "
                                       "terminals, through_bolts or ear")  # fmt: skip
    state: Literal["present", "missing", "damaged", "unseen"]
    confidence: float = Field(description="probability of the state (0..1)")
    looked: float = Field(description="share of its expected surface the scans could see")
    centre_object_m: list[float] = Field(description="where it is, object frame [m]")


class DeviationOut(BaseModel):
    """A region where the part differs from its family."""

    kind: Literal["attachment", "missing"]
    tag: str | None
    centre_object_m: list[float]
    size_mm: float
    points: int = Field(description="scanned voxels of the region (0 for missing surface)")
    at_component: str


class ConditionOut(BaseModel):
    """The condition report of a session's part, from its scans so far."""

    model_config = ConfigDict(
        json_schema_extra={"examples": [{
            "session_id": "9c1e0a6d4e57", "part_id": "stator-0042", "scans_done": 6,
            "tags": ["missing:solenoid", "missing:terminals"],
            "probabilities": {"missing:solenoid": 0.99},
            "components": [{"component": "solenoid", "state": "missing", "confidence": 0.99,
                            "looked": 0.97, "centre_object_m": [0.01, 0.0, 0.09]}],
            "deviations": [], "reference": {"name": "classic/356264108", "scale": 1.0,
                                            "fit_mm": 1.5, "reliable": True},
            "report_ms": 900.0}]}
    )  # fmt: skip

    session_id: str
    part_id: str | None
    scans_done: int
    tags: list[str] = Field(description="condition tags said, in the manifest's vocabulary")
    probabilities: dict[str, float] = Field(description="every tag's probability")
    components: list[ComponentStateOut]
    deviations: list[DeviationOut]
    reference: dict[str, bool | str | float] = Field(
        description="the intact reference compared with: name, scale, fit [mm], and whether "
        "the fit is reliable (if not, nothing is said and every component is unseen)"
    )
    report_ms: float
