"""Align intact references to a scanned cloud: a trimmed similarity ICP.

The family's members differ in 28 parameters and an overall scale (0.7-1.4 in the returns
stream), so the map from the cloud (object frame) into a reference's frame is a similarity:
``p_ref = s R p + t``. Its rotation starts from the clampings the shape prior finds for the cloud
(lying or standing, its yaw); its scale from the extent along the motor axis. Each ICP step pairs
every cloud point with its nearest reference sample, keeps the closest ``keep`` share (a missing
component leaves reference surface unpaired, an attachment leaves cloud points far from any
sample: neither may pull the fit) and solves the pairs in closed form (Umeyama 1991, with scale).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from agents.common.frames import rot_z
from agents.inspection.references import Reference, ReferenceAtlas

__all__ = ["AlignConfig", "Alignment", "align", "umeyama"]


@dataclass(frozen=True)
class AlignConfig:
    """How references are aligned.

    Attributes:
        keep: share of the pairs each step keeps (the closest).
        screen_points, screen_iterations: every reference in every start is screened with this
            many cloud points and steps, the best ``second`` of them ``second_iterations`` more.
        refine: screened alignments refined with ``fit_points`` and ``iterations``.
        yaw_starts, yaw_references: the best ``yaw_references`` references of each layout
            family are screened again
            from ``yaw_starts`` turns about the table's axis of each start: a part standing on
            its end cap is nearly round about it, and the prior's yaw of it may be half a turn
            off (what the solenoid, the ear and the flange's holes tell apart).
        roll_steps: each refined alignment is tried at this many rolls about the motor's axis
            and kept at the one with the lowest capped distance (``_best_roll``).
    """

    keep: float = 0.8
    screen_points: int = 150
    screen_iterations: int = 2
    second: int = 16
    second_iterations: int = 6
    refine: int = 4
    fit_points: int = 2000
    iterations: int = 25
    yaw_starts: int = 8
    yaw_references: int = 4
    roll_steps: int = 24


class Alignment(NamedTuple):
    """A reference aligned to the cloud: ``p_ref = scale * R @ p + t`` maps the cloud into the
    reference's frame; ``residual_m`` is the trimmed mean distance in the cloud's units."""

    reference: int
    scale: float
    R: np.ndarray
    t: np.ndarray
    residual_m: float

    def to_reference(self, points: np.ndarray) -> np.ndarray:
        return self.scale * np.asarray(points) @ self.R.T + self.t

    def to_object(self, points_ref: np.ndarray) -> np.ndarray:
        """Reference-frame points into the cloud's (object) frame."""
        return ((np.asarray(points_ref) - self.t) @ self.R) / self.scale

    def normals_to_object(self, normals_ref: np.ndarray) -> np.ndarray:
        return np.asarray(normals_ref) @ self.R


def umeyama(src: np.ndarray, dst: np.ndarray) -> tuple[float, np.ndarray, np.ndarray]:
    """The similarity (s, R, t) minimising sum |s R src + t - dst|^2 (Umeyama 1991)."""
    mu_s, mu_d = src.mean(0), dst.mean(0)
    a, b = src - mu_s, dst - mu_d
    cov = b.T @ a / len(src)
    U, D, Vt = np.linalg.svd(cov)
    S = np.eye(3)
    if np.linalg.det(U) * np.linalg.det(Vt) < 0:
        S[2, 2] = -1.0
    R = U @ S @ Vt
    var = float((a**2).sum() / len(src))
    s = float(np.trace(np.diag(D) @ S) / max(var, 1e-18))
    return s, R, mu_d - s * R @ mu_s


# a pair farther apart than this is no correspondence (and k-d queries stop looking there)
_REACH_M = 0.03
# the capped distance that ranks rolls and alignments
_CAP_M = 0.01


def _icp(ref: Reference, cloud: np.ndarray, s: float, R: np.ndarray, t: np.ndarray,
         iterations: int, keep: float) -> tuple[float, np.ndarray, np.ndarray, float]:  # fmt: skip
    n_keep = max(3, int(keep * len(cloud)))
    for _ in range(iterations):
        d, j = ref.tree.query(s * cloud @ R.T + t, distance_upper_bound=_REACH_M)
        order = np.argpartition(d, n_keep - 1)[:n_keep]
        order = order[np.isfinite(d[order])]
        if len(order) < 3:
            break
        s, R, t = umeyama(cloud[order], ref.points[j[order]])
    d, _ = ref.tree.query(s * cloud @ R.T + t, distance_upper_bound=_REACH_M)
    d = np.minimum(d, _REACH_M)  # a point beyond reach counts at the reach
    residual = float(np.partition(d, n_keep - 1)[:n_keep].mean()) / s
    return s, R, t, residual


def _start(ref: Reference, cloud: np.ndarray, R: np.ndarray) -> tuple[float, np.ndarray]:
    """Scale and translation that put the rotated cloud's box on the reference's: the extent
    along the motor axis sets the scale (the axis is seen end to end from any side). The box is
    the cloud's 2-98 % one: a cable stub or a bracket must not stretch it."""
    turned = cloud @ R.T
    lo, hi = np.percentile(turned, (2.0, 98.0), axis=0)
    rlo, rhi = ref.bounds
    s = float((rhi[0] - rlo[0]) / max(hi[0] - lo[0], 1e-6))
    s = float(np.clip(s, 0.5, 2.0))
    centre, rcentre = 0.5 * (lo + hi) * s, 0.5 * (rlo + rhi)
    t = rcentre - centre
    t[2] = rhi[2] - s * hi[2] if R[2, 2] > 0.5 else t[2]  # lying: the top is seen, match it
    return s, t


def align(
    atlas: ReferenceAtlas,
    cloud: np.ndarray,
    rotations: Sequence[np.ndarray],
    config: AlignConfig | None = None,
) -> list[Alignment]:
    """The references aligned to ``cloud``, best (lowest residual) first.

    Args:
        atlas: the intact references.
        cloud: (M, 3) the scanned cloud in the object frame [m], M >= 3.
        rotations: starting rotations from the object frame into a reference's frame (the
            inverse of a clamping's rotation).
        config: the screening and refinement settings.
    """
    config = config or AlignConfig()
    cloud = np.asarray(cloud, dtype=np.float64)
    rng = np.random.default_rng(0)
    screen = cloud[rng.permutation(len(cloud))[: config.screen_points]]
    fit = cloud[rng.permutation(len(cloud))[: config.fit_points]]
    screened = []
    for k, ref in enumerate(atlas.references):
        for R in rotations:
            s, t = _start(ref, cloud, R)
            s, R1, t1, res = _icp(ref, screen, s, R, t, config.screen_iterations, config.keep)
            screened.append((res, k, s, R1, t1))
    screened.sort(key=lambda x: x[0])
    ranked = list(dict.fromkeys(k for _, k, *_ in screened))
    families = {atlas.references[k].family for k in ranked}
    best_refs = [k for f in sorted(families)
                 for k in [k for k in ranked if atlas.references[k].family == f][
                     : config.yaw_references]]  # fmt: skip
    turns = [rot_z(360.0 * i / config.yaw_starts)[:3, :3] for i in range(1, config.yaw_starts)]
    for k in best_refs:
        ref = atlas.references[k]
        for R0 in rotations:
            for turn in turns:
                R = R0 @ turn.T  # the start's clamping turned further about the table's axis
                s, t = _start(ref, cloud, R)
                s, R1, t1, res = _icp(ref, screen, s, R, t, config.screen_iterations, config.keep)
                screened.append((res, k, s, R1, t1))
    screened.sort(key=lambda x: x[0])
    second = []
    for _, k, s, R, t in screened[: config.second]:
        s, R, t, res = _icp(atlas.references[k], screen, s, R, t, config.second_iterations,
                            config.keep)  # fmt: skip
        second.append((res, k, s, R, t))
    second.sort(key=lambda x: x[0])
    out = []
    for _, k, s, R, t in second[: config.refine]:
        ref = atlas.references[k]
        s, R, t, res = _icp(ref, fit, s, R, t, config.iterations, config.keep)
        s, R, t = _best_roll(ref, fit, s, R, t, config.roll_steps)
        s, R, t, res = _icp(ref, fit, s, R, t, config.iterations, config.keep)
        out.append((_capped(ref, fit, s, R, t), Alignment(k, s, R, t, res)))
    return [a for _, a in sorted(out, key=lambda x: x[0])]


def _capped(ref: Reference, cloud: np.ndarray, s: float, R: np.ndarray, t: np.ndarray) -> float:
    """Mean distance of every cloud point to the reference, each capped at ``_CAP_M``: unlike
    the trimmed residual it counts the solenoid, the ear and the flange's holes, the few points
    that tell a part's roll about its axis (an attachment costs at most the cap)."""
    d, _ = ref.tree.query(s * cloud @ R.T + t, distance_upper_bound=_CAP_M)
    return float(np.minimum(d, _CAP_M).mean()) / s


def _best_roll(ref: Reference, cloud: np.ndarray, s: float, R: np.ndarray, t: np.ndarray,
               steps: int) -> tuple[float, np.ndarray, np.ndarray]:  # fmt: skip
    """The alignment turned about the reference's motor axis (x through the yoke's middle) by
    the multiple of 360 / ``steps`` degrees with the lowest capped distance: the yoke is round,
    so a trimmed fit can settle at any roll once the solenoid is trimmed away as outliers."""
    centre = ref.axis_centre
    best = (_capped(ref, cloud, s, R, t), R, t)
    for k in range(1, steps):
        a = 2 * np.pi * k / steps
        Rx = np.array([[1.0, 0.0, 0.0], [0.0, np.cos(a), -np.sin(a)], [0.0, np.sin(a), np.cos(a)]])
        R2, t2 = Rx @ R, Rx @ (t - centre) + centre
        score = _capped(ref, cloud, s, R2, t2)
        if score < best[0]:
            best = (score, R2, t2)
    return s, best[1], best[2]
