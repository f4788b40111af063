"""What the scans show of each component of the part: the evidence the condition report reads.

An intact reference of the family is aligned to the cloud (``agents.inspection.alignment``), each
of its components nudged onto the cloud on its own (a member of the family may carry its solenoid
a few millimetres further back than the reference), and then, per component:

- ``looked``: the share of its reference surface that the views taken could see (ray-cast on the
  aligned reference from each scan's camera pose, the scanner's own visibility test); a component
  no view could see is ``unseen``, whatever the cloud says;
- ``explained_near`` / ``explained_far``: the share of that looked-at surface with a scanned
  point within 4 mm / 8 mm (a present component is explained, a missing one leaves its surface
  empty, a broken one part of it);
- ``sunk_mm``: how far the scanned surface lies beneath the component's (the median offset of
  the nearest scanned points along the reference's outward normals): a bolt head that is gone
  leaves the end cap a head's height below where the head's top would be;
- ``distal_near`` / ``distal_sunk_mm``: the same on its distal surface only (samples more than
  3 mm from any other component's), where a neighbour cannot stand in for it;
- ``pit_mm`` / ``pit_points``: on the yoke and the solenoid can, the deepest cluster of scanned
  points inside a cylinder fitted to the cloud there (``agents.inspection.surface``): a dent;
- ``sector_gap``: on the flange and the nose, how much more of the looked-at surface is empty
  in the emptiest 30-degree sector about the motor's axis than in the median one (a segment
  broken off, a chip out of the lip, leave one sector empty; a reference a little off leaves
  all alike);
- ``reach_mm``: how far from every other component the explained samples reach (a snapped
  ear's stump still stands a few millimetres off the yoke, a missing ear leaves nothing there
  that the yoke's own points do not explain);
- ``shift_mm``: how far the component had to be nudged (the terminals start from the solenoid's
  nudge: they sit on its cap; the bolt heads from the end cap's, which slides along the axis).

And of the cloud: the points no reference surface explains (more than 6 mm from it), in
connected clusters, each with its size, its centre, the component it hangs from and how far it
stands out (an attachment is material the family does not have).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
import trimesh
from scipy.spatial import cKDTree

from agents.inspection.alignment import Alignment
from agents.inspection.references import Reference
from agents.inspection.surface import clusters, pits
from agents.scanner import CameraModel
from agents.scanner.raycast import RayScene
from agents.scanner.visibility import visible
from motorgen.spec import COMPONENTS, LABELS

__all__ = ["ComponentEvidence", "EvidenceConfig", "Unexplained", "component_evidence"]


@dataclass(frozen=True)
class EvidenceConfig:
    """Distances of the evidence [m].

    Attributes:
        near_m, far_m: a reference sample is explained by a scanned point this close.
        nudge_m: a component is nudged by at most this.
        unexplained_m: a scanned point farther than this from the reference is unexplained.
        cluster_m: unexplained points this close belong to one cluster.
    """

    near_m: float = 0.004
    far_m: float = 0.008
    nudge_m: float = 0.008
    unexplained_m: float = 0.006
    cluster_m: float = 0.009
    distal_m: float = 0.003


class ComponentEvidence(NamedTuple):
    """What the scans show of one component (see the module docstring)."""

    component: str
    samples: int
    looked: float
    explained_near: float
    explained_far: float
    sunk_mm: float
    distal_near: float
    distal_sunk_mm: float
    shift_mm: float
    centre_object_m: tuple[float, float, float]
    reach_mm: float = 0.0
    pit_mm: float = 0.0
    pit_points: int = 0
    sector_gap: float = 0.0


class Unexplained(NamedTuple):
    """A cluster of scanned points the aligned reference does not explain: its size, where it
    is, the component it hangs from (that of the reference surface nearest its closest points:
    a cable stub leaves a terminal, a bracket a bolt head, however far they then reach) and how
    far it stands out from the reference (90th percentile of its points' distances: a member's
    solenoid a few millimetres longer than the reference's stands out a few millimetres, a
    cable stub or a bracket's leg tens)."""

    points: int
    centre_object_m: tuple[float, float, float]
    extent_mm: float
    at_component: str
    out_mm: float = 0.0


# a component mounted on another starts its nudge from its carrier's
_CARRIED_BY = {"terminals": "solenoid", "pinion": "nose", "through_bolts": "end_cap"}
# bolt heads stand a few millimetres proud of the end cap's face, across the motor's axis:
# nudged along the axis, a missing one's samples would slide onto that face and look explained
_ACROSS_AXIS = ("through_bolts",)
# the end cap is the body the alignment fits, but a member's end cap may end a few millimetres
# before or after the reference's (its length is a parameter): it slides along the axis only
_ALONG_AXIS = ("end_cap",)


def _nudge(
    samples: np.ndarray,
    tree: cKDTree,
    limit_m: float,
    fixed_axis: np.ndarray | None = None,
    steps: int = 4,
    only_axis: np.ndarray | None = None,
) -> np.ndarray:
    """The translation (<= ``limit_m``) that moves ``samples`` onto the cloud: the median of
    their offsets to their nearest scanned points within reach, a few times; none along
    ``fixed_axis`` (a unit vector) when given, only along ``only_axis`` when that is."""
    shift = np.zeros(3)
    for _ in range(steps):
        d, j = tree.query(samples + shift, distance_upper_bound=2.0 * limit_m)
        ok = np.isfinite(d)
        if ok.sum() < 5:
            break
        step = np.median(tree.data[j[ok]] - (samples[ok] + shift), axis=0)
        if fixed_axis is not None:
            step -= (step @ fixed_axis) * fixed_axis
        if only_axis is not None:
            step = (step @ only_axis) * only_axis
        shift = shift + step
        norm = np.linalg.norm(shift)
        if norm > limit_m:
            shift *= limit_m / norm
    return shift


def _looked(
    mesh_object: trimesh.Trimesh,
    camera: CameraModel,
    T_object_scans: Sequence[np.ndarray],
    points: np.ndarray,
    normals: np.ndarray,
) -> np.ndarray:
    """Which reference samples some scan could see (the reference's own occlusion)."""
    seen = np.zeros(len(points), dtype=bool)
    if not len(T_object_scans):
        return seen
    scene = RayScene(mesh_object)
    for T in T_object_scans:
        seen |= visible(scene, camera, np.asarray(T), points, normals)
    return seen


def component_evidence(
    reference: Reference,
    alignment: Alignment,
    cloud: np.ndarray,
    T_object_scans: Sequence[np.ndarray],
    camera: CameraModel,
    config: EvidenceConfig | None = None,
) -> tuple[list[ComponentEvidence], list[Unexplained]]:
    """The evidence of every component and the unexplained clusters (module docstring).

    Args:
        reference: the aligned intact reference.
        alignment: its alignment to the cloud.
        cloud: (M, 3) the cumulative cloud in the object frame [m].
        T_object_scans: the scans' camera poses in the object frame.
        camera: the scanner model (its visibility test).
        config: the distances.
    """
    config = config or EvidenceConfig()
    cloud = np.asarray(cloud, dtype=np.float64)
    tree = cKDTree(cloud)
    points = alignment.to_object(reference.points)
    normals = alignment.normals_to_object(reference.normals)
    mesh = trimesh.Trimesh(alignment.to_object(reference.vertices), reference.faces,
                           process=False)  # fmt: skip
    looked = _looked(mesh, camera, T_object_scans, points, normals)
    placed = points.copy()
    axis = alignment.normals_to_object(np.array([1.0, 0.0, 0.0]))  # the motor's axis
    out = []
    shifts: dict[str, np.ndarray] = {}
    for name in COMPONENTS:
        idx = reference.component(name)
        if not len(idx):
            continue
        at = idx[looked[idx]]
        shift = shifts.get(_CARRIED_BY.get(name, ""), np.zeros(3))
        if name != "housing" and len(at) >= 5:  # the yoke is the body the alignment fits
            fixed = axis if name in _ACROSS_AXIS else None
            only = axis if name in _ALONG_AXIS else None
            shift = shift + _nudge(points[at] + shift, tree, config.nudge_m, fixed, only_axis=only)
        shifts[name] = shift
        placed[idx] = points[idx] + shift
        d, j = tree.query(placed[at]) if len(at) else (np.empty(0), np.empty(0, dtype=int))
        gap = _sector_gap(reference, at, d > config.near_m) if name in _SECTORED else 0.0
        close = d <= config.far_m
        offsets = np.einsum("ij,ij->i", cloud[j[close]] - placed[at[close]], normals[at[close]])
        distal = reference.other_distance[at] >= config.distal_m
        if not distal.any():
            distal = np.ones(len(at), dtype=bool)
        sunk_distal = -offsets[distal[close]] if close.any() else np.empty(0)
        explained = reference.other_distance[at][d <= config.near_m]
        out.append(
            ComponentEvidence(
                component=name,
                samples=len(idx),
                looked=float(looked[idx].mean()),
                explained_near=float((d <= config.near_m).mean()) if len(d) else 0.0,
                explained_far=float(close.mean()) if len(d) else 0.0,
                sunk_mm=float(-1e3 * np.median(offsets)) if len(offsets) else 0.0,
                distal_near=float((d[distal] <= config.near_m).mean()) if len(d) else 0.0,
                distal_sunk_mm=float(1e3 * np.median(sunk_distal)) if len(sunk_distal) else 0.0,
                shift_mm=float(1e3 * np.linalg.norm(shift)),
                sector_gap=gap,
                reach_mm=float(1e3 * explained.max()) if len(explained) else 0.0,
                centre_object_m=tuple(float(v) for v in placed[idx].mean(0)),
            )
        )
    # every scanned point's nearest placed reference sample: what the pits and the
    # unexplained material both read
    nearest = cKDTree(placed).query(cloud)
    out = _with_pits(out, reference, alignment, cloud, nearest, config)
    return out, _unexplained(cloud, nearest, reference.labels, config)


# the components whose damage takes a sector about the axis away (a broken segment, a chip)
_SECTORED = ("flange", "nose")
_SECTORS, _MIN_SECTOR_SAMPLES = 12, 8


def _sector_gap(reference: Reference, at: np.ndarray, empty: np.ndarray) -> float:
    """The emptiest sector's share of empty looked-at samples less the median sector's (angles
    about the motor's axis in the reference's frame: y = 0, z at the yoke's middle)."""
    zc = reference.axis_centre[2]
    p = reference.points[at]
    sector = ((np.arctan2(p[:, 2] - zc, p[:, 1]) + np.pi) / (2 * np.pi) * _SECTORS).astype(int)
    shares = [empty[sector == k].mean() for k in range(_SECTORS)
              if (sector == k).sum() >= _MIN_SECTOR_SAMPLES]  # fmt: skip
    return float(max(shares) - np.median(shares)) if len(shares) >= 3 else 0.0


# the round surfaces a dent or a gouge is looked for on, and how far inside their main
# cylinder's ends (a member's crimp or band lies a few millimetres off the reference's) [m]
_ROUND = ("housing", "solenoid")
_END_CLEARANCE_M = 0.006


def _with_pits(
    evidence: list[ComponentEvidence],
    reference: Reference,
    alignment: Alignment,
    cloud: np.ndarray,
    nearest: tuple[np.ndarray, np.ndarray],
    config: EvidenceConfig,
) -> list[ComponentEvidence]:
    d, j = nearest
    out = []
    for e in evidence:
        if e.component not in _ROUND:
            out.append(e)
            continue
        label = LABELS.index(e.component)
        on = (reference.labels[j] == label) & (d <= config.unexplained_m)
        on &= reference.other_distance[j] >= 2 * config.distal_m
        pts = alignment.to_reference(cloud[on])
        x_lo, x_hi = reference.round_range(e.component)
        x_lo, x_hi = x_lo + _END_CLEARANCE_M, x_hi - _END_CLEARANCE_M
        pts = pts[(pts[:, 0] > x_lo) & (pts[:, 0] < x_hi)]
        pit = pits(pts)
        out.append(e._replace(pit_mm=1e3 * pit.depth_m / alignment.scale, pit_points=pit.points))
    return out


# a cluster hangs from the component nearest its this many closest points
_ROOT_POINTS = 5


def _unexplained(
    cloud: np.ndarray,
    nearest: tuple[np.ndarray, np.ndarray],
    labels: np.ndarray,
    config: EvidenceConfig,
) -> list[Unexplained]:
    d, j = nearest
    far = np.flatnonzero(d > config.unexplained_m)
    if not len(far):
        return []
    pts = cloud[far]
    n, which = clusters(pts, config.cluster_m)
    found = []
    for k in range(n):
        members = np.flatnonzero(which == k)
        dist = d[far[members]]
        root = members[np.argsort(dist, kind="stable")[:_ROOT_POINTS]]
        near_labels = labels[j[far[root]]]
        at = LABELS[int(np.bincount(near_labels, minlength=len(LABELS)).argmax())]
        c = pts[members]
        extent_mm = float(1e3 * np.linalg.norm(c.max(0) - c.min(0)))
        centre = tuple(float(v) for v in c.mean(0))
        out_mm = float(1e3 * np.percentile(dist, 90))
        found.append(Unexplained(len(members), centre, extent_mm, at, out_mm))
    return sorted(found, key=lambda u: -u.points)
