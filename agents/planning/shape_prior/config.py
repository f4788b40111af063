"""How a shape prior is built and read, and what it says of a cloud: its settings and hypotheses."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, NamedTuple

from agents.baselines.setcover import SetCoverGrid
from agents.env.placement import POSES

__all__ = ["FORMAT", "READABLE_FORMATS", "Hypothesis", "PriorConfig"]


# the arrays and keys a prior's files hold; format 1 had no distance fields, format 2 no meshes
# (still read: its off-grid scans count only what the cloud explains)
FORMAT = 3
READABLE_FORMATS = (2, 3)


@dataclass(frozen=True)
class PriorConfig:
    """How a shape prior is built and read.

    Attributes:
        n_samples: surface samples per part and clamping (a multiple of 8: masks are bit-packed).
        sub_yaws_deg: the yaws rendered per part and pose, within one table step.
        poses: the clampings' poses (``agents.env.placement.POSES``).
        field_voxel_m: voxel of each part's distance field, sampled at voxel corners [m].
        fit_clip_m: a point's distance to a hypothesis counts at most this in its fit [m] (a
            damaged or foreign feature must not veto an otherwise good match); the fields reach
            this far beyond the part.
        fit_points: cloud points the fit uses (a seeded subset).
        screen_points, screen_keep: every hypothesis is screened with the first
            ``screen_points`` of them on the fields at every ``screen_stride``-th corner, the
            best ``screen_keep`` are fitted with all, interpolated.
        screen_stride: corners skipped by the screen (2: a 2 x ``field_voxel_m`` lattice).
        seen_voxel_m, seen_reach: a hypothesis' sample counts as seen when an observed point
            lies in a voxel (of this size [m]) within ``seen_reach`` voxels of the sample's along
            each axis: 3-6 mm at the defaults (the cloud is voxelised at 4 mm; 2 mm and 2 voxels
            gave the same scans on validation parts, slower).
        top_k: hypotheses the expected gain averages over.
        tau_m: softness of their weights, exp(-(fit - best fit) / tau_m).
        grid: the candidate views (set cover's grid).
    """

    n_samples: int = 2048
    sub_yaws_deg: tuple[float, ...] = (0.0, 10.0, 20.0)
    poses: tuple[str, ...] = POSES
    field_voxel_m: float = 0.004
    fit_clip_m: float = 0.02
    fit_points: int = 400
    screen_points: int = 64
    screen_keep: int = 40
    screen_stride: int = 2
    seen_voxel_m: float = 0.003
    seen_reach: int = 1
    top_k: int = 10
    tau_m: float = 0.003
    grid: SetCoverGrid = field(default_factory=SetCoverGrid)

    def __post_init__(self) -> None:
        if self.n_samples < 8 or self.n_samples % 8:
            raise ValueError(f"n_samples = {self.n_samples} must be a positive multiple of 8")
        step = 360.0 / self.grid.n_turntable
        if not self.sub_yaws_deg or any(not 0.0 <= y < step for y in self.sub_yaws_deg):
            raise ValueError(f"sub_yaws_deg {self.sub_yaws_deg} must lie in [0, {step:g})")
        if not self.poses or any(p not in POSES for p in self.poses):
            raise ValueError(f"poses {self.poses} must be from {POSES}")
        if min(self.field_voxel_m, self.seen_voxel_m, self.fit_clip_m) <= 0.0:
            raise ValueError("field_voxel_m, seen_voxel_m and fit_clip_m must be > 0")
        if min(self.screen_stride, self.screen_points, self.screen_keep, self.top_k) < 1:
            raise ValueError("screen_stride, screen_points, screen_keep and top_k must be >= 1")

    @classmethod
    def from_dict(cls, raw: dict[str, Any]) -> PriorConfig:
        raw = dict(raw)
        raw["grid"] = SetCoverGrid(**raw.get("grid", {}))
        for name in ("sub_yaws_deg", "poses"):
            if name in raw:
                raw[name] = tuple(raw[name])
        return cls(**raw)


class Hypothesis(NamedTuple):
    """One clamping of one library part: rendered set ``index`` turned by ``steps`` table
    steps (yaw = its sub-yaw + steps x 30 deg), its fit [m] and its weight."""

    index: int
    steps: int
    fit_m: float
    weight: float
