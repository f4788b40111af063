"""Closed-form inverse kinematics of UR arms (DH convention, offset spherical wrist).

The derivation follows Hawkins, "Analytic Inverse Kinematics for the Universal Robots UR-5/UR-10
Arms" (2013). theta234 is taken from the flange x axis seen in frame 1, which stays defined at
the wrist singularity (sin theta5 = 0) where Hawkins' theta6 formula degenerates: any theta6 is
then compensated by theta234. The eight branches are computed with scalar `math`: on length-8
arrays numpy's per-call overhead made the same formulas 5x slower (measured 63 us vs 12 us).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

_TWO_PI = 2.0 * math.pi
# The 64 ways to pick, for each of the 6 joints, the angle itself or its other 2 pi equivalent.
_ALT_PATTERNS = ((np.arange(64)[:, None] >> np.arange(6)[None, :]) & 1).astype(bool)


class DH(NamedTuple):
    """The six non-zero DH lengths of a UR arm [m] (a1 = d2 = d3 = 0)."""

    d1: float
    a2: float
    a3: float
    d4: float
    d5: float
    d6: float


UR10E_DH = DH(d1=0.1807, a2=-0.6127, a3=-0.57155, d4=0.17415, d5=0.11985, d6=0.11655)


def ik_closed_form(T_base_flange: np.ndarray, dh: DH = UR10E_DH) -> np.ndarray:
    """All closed-form solutions for one flange pose, each joint wrapped to [-pi, pi).

    Args:
        T_base_flange: 4x4 pose of the flange (tool0) in the DH base frame [m].
        dh: the arm's DH lengths [m].

    Returns:
        (K, 6) joint angles [rad], K <= 8 (shoulder x wrist x elbow branches); branches the
        pose cannot reach are dropped, so K = 0 means out of reach.
    """
    return np.array(ik_rows(T_base_flange, dh), dtype=float).reshape(-1, 6)


def ik_rows(T_base_flange: np.ndarray, dh: DH = UR10E_DH) -> list[tuple[float, ...]]:
    """`ik_closed_form` as a list of 6-tuples, for callers that go on in scalar Python."""
    d1, a2, a3, d4, d5, d6 = dh
    (r00, r01, r02, x6), (r10, r11, r12, y6), (r20, _, r22, z6) = T_base_flange[:3].tolist()
    p5x, p5y, p5z = x6 - d6 * r02, y6 - d6 * r12, z6 - d6 * r22
    rho = math.hypot(p5x, p5y)
    if rho <= abs(d4):
        return []
    base = math.atan2(p5y, p5x) + 0.5 * math.pi
    dev = math.acos(d4 / rho)
    sum_sq, den = a2 * a2 + a3 * a3, 2.0 * a2 * a3
    out = []
    for t1 in (base + dev, base - dev):
        c1, s1 = math.cos(t1), math.sin(t1)
        c5 = min(1.0, max(-1.0, s1 * r02 - c1 * r12))
        a5 = math.acos(c5)
        u, v = c1 * r11 - s1 * r01, s1 * r00 - c1 * r10
        ang_x = math.atan2(r20, c1 * r00 + s1 * r10)
        qx, qz = c1 * p5x + s1 * p5y, p5z - d1
        for w in (1.0, -1.0):
            t6 = math.atan2(w * u, w * v)
            t234 = ang_x - math.atan2(math.sin(t6), c5 * math.cos(t6))
            px, py = qx - d5 * math.sin(t234), qz + d5 * math.cos(t234)
            c3 = (px * px + py * py - sum_sq) / den
            if abs(c3) > 1.0:
                continue
            a3_angle, phi = math.acos(c3), math.atan2(py, px)
            for t3 in (a3_angle, -a3_angle):
                t2 = phi - math.atan2(a3 * math.sin(t3), a2 + a3 * c3)
                out.append((t1, t2, t3, t234 - t2 - t3, w * a5, t6))
    return [tuple((x + math.pi) % _TWO_PI - math.pi for x in row) for row in out]


def expand_periodic(q: np.ndarray, lower: np.ndarray, upper: np.ndarray) -> np.ndarray:
    """Every 2 pi equivalent of each configuration that lies inside the joint limits.

    Args:
        q: (K, 6) joint angles [rad], each in [-pi, pi).
        lower: (6,) lower joint limits [rad], >= -2 pi.
        upper: (6,) upper joint limits [rad], <= 2 pi.

    Returns:
        (M, 6) configurations [rad], grouped by the row of q they come from.
    """
    alt = q - np.where(q >= 0.0, _TWO_PI, -_TWO_PI)
    alt_ok = (alt >= lower) & (alt <= upper)
    own_ok = np.all((q >= lower) & (q <= upper), axis=1)
    usable = np.all(~_ALT_PATTERNS[None] | alt_ok[:, None, :], axis=2) & own_ok[:, None]
    cand = np.where(_ALT_PATTERNS[None], alt[:, None, :], q[:, None, :])
    return cand[usable]


def nearest_first(
    rows: list[tuple[float, ...]], q_ref: np.ndarray, lower: np.ndarray, upper: np.ndarray
) -> list[list[float]]:
    """Each row's 2 pi equivalent nearest to q_ref joint by joint within the bounds, rows
    with a joint that has none dropped, nearest to q_ref (joint-space L1) first.

    Kinematics and collision are 2 pi periodic and the distance is a sum over joints, so this
    is the only equivalent a nearest-solution search has to look at.

    Scalar Python on purpose: on at most 8 rows, the dozen numpy calls this replaces cost more
    than the arithmetic (reach() spent ~100 us of its ~200 us in them).

    Args:
        rows: joint angle rows [rad] (`ik_rows`).
        q_ref: (6,) reference configuration [rad].
        lower: (6,) lower bounds [rad] (the limits, or `JointWalls.piece`).
        upper: (6,) upper bounds [rad].

    Returns:
        Rows of 6 joint angles [rad].
    """
    ref, lo, hi = q_ref.tolist(), lower.tolist(), upper.tolist()
    found = []
    for row in rows:
        near, dist = [], 0.0
        for x, r, a, b in zip(row, ref, lo, hi, strict=True):
            y = r + (x - r + math.pi) % _TWO_PI - math.pi
            if y > b:
                y -= _TWO_PI
            elif y < a:
                y += _TWO_PI
            if not a <= y <= b:
                break
            near.append(y)
            dist += abs(y - r)
        else:
            found.append((dist, near))
    found.sort(key=lambda item: item[0])
    return [near for _, near in found]
