"""How far the bodies of a collision pair can close in between two checked samples of a
joint path, and so how densely a path must be checked.

Along a straight joint-space segment q(s) = q0 + s dq (s in [0, 1]), a point p carried by the
arm moves at |dp/ds| <= sum_J |dq_J| dist(p, axis_J) over the joints J that carry it.
`motion_radii` bounds dist(p, axis_J) for every point of a body by R_J, from the kinematic
chain and the body's enclosing points (the triangle inequality, no sampling), so over a
sub-step dq no point moves more than D = |dq| . R, R the largest radii of all bodies.

A robot-station pair closes in by at most that (the station does not move during a motion);
two robot bodies a and b (b further down the chain) by at most the motion of b seen from a's
link, which only the joints between them cause, so by no more than D either. Every
configuration between two checked samples lies within half a sub-step of one of them, so with
D <= 2 slack (`densify` with d_max = 2 slack) no pair comes closer than its margin m minus
slack anywhere along the path if every checked sample keeps it beyond m; with slack < m the
enclosing geometry never touches.

The wrist's own pairs (forearm, wrist links, scanner: ``MotionBound.wrist_pairs``) stay a few
centimetres apart in every configuration, but move relative to each other only through the
wrist joints, whose radii are a fraction of the shoulder's: `MotionBound.wrist` bounds that
relative motion, so they need far fewer samples than the pairs the whole arm moves.
"""

from __future__ import annotations

from collections.abc import Sequence
from itertools import combinations
from typing import NamedTuple

import numpy as np
import pinocchio as pin

from agents.cell.robot_geometry import Body


def motion_radii(
    model: pin.Model, bodies: Sequence[Body], n_joints: int = 6
) -> dict[str, np.ndarray]:
    """Per body group, R_J [m]: a bound on the distance from joint J's axis of any of its
    points, over every configuration.

    For a body carried by joint K: its own joint's axis exactly (the points' distance from
    the z axis of its frame); an earlier joint J through the next joint's origin,
    dist(p, axis_J) <= dist(o_J+1, axis_J) + |o_J+2 - o_J+1| + ... + |o_K - o_K-1| + |p - o_K|.

    Args:
        model: the kinematic model; joints 1..n_joints form a serial chain.
        bodies: the robot's bodies with their enclosing points in their joint frames.
        n_joints: arm joints.

    Returns:
        group -> (n_joints,) radii [m], index 0 = shoulder pan; zeros for fixed bodies.
    """
    t = [np.zeros(3)] + [model.jointPlacements[k].translation for k in range(1, n_joints + 1)]
    out: dict[str, np.ndarray] = {}
    for b in bodies:
        radii = out.setdefault(b.group, np.zeros(n_joints))
        K = b.joint
        if K == 0:
            continue
        reach = float(np.linalg.norm(b.points, axis=1).max()) + b.pad
        radii[K - 1] = max(radii[K - 1], float(np.hypot(*b.points[:, :2].T).max()) + b.pad)
        for J in range(1, K):
            chain = sum(float(np.linalg.norm(t[i])) for i in range(J + 2, K + 1))
            bound = float(np.hypot(*t[J + 1][:2])) + chain + reach
            radii[J - 1] = max(radii[J - 1], bound)
    return out


class MotionBound(NamedTuple):
    """Per-joint bounds R [m] of the dense check (the module docstring).

    Attributes:
        all: (6,) the largest R_J over the robot's bodies: bounds how fast any pair closes in.
        wrist_pairs: robot group pairs whose bodies both ride on the forearm or further out.
        wrist: (6,) bound on their relative motion: R_J of the further body over the joints
            between the two (zero for the shoulder and elbow joints).
    """

    all: np.ndarray
    wrist_pairs: frozenset[frozenset[str]]
    wrist: np.ndarray


def motion_bound(
    radii: dict[str, np.ndarray], bodies: Sequence[Body], forearm_joint: int = 3
) -> MotionBound:
    """The dense check's bounds from `motion_radii`.

    Args:
        radii: group -> (6,) R_J of its bodies (`motion_radii`).
        bodies: the robot's bodies (their groups and joints).
        forearm_joint: pinocchio index of the first joint whose bodies count as the wrist's.
    """
    joint = {b.group: b.joint for b in bodies}
    wrist, pairs = np.zeros(6), set()
    for a, b in combinations(sorted(joint, key=joint.__getitem__), 2):
        if joint[a] < forearm_joint:
            continue
        pairs.add(frozenset((a, b)))
        relative = radii[b].copy()
        relative[: joint[a]] = 0.0  # joints up to a's move both bodies alike
        wrist = np.maximum(wrist, relative)
    return MotionBound(np.max(list(radii.values()), axis=0), frozenset(pairs), wrist)


def densify(q_path: np.ndarray, radii: np.ndarray, d_max: float) -> np.ndarray:
    """Linear interpolation of a joint path so that no body point moves more than d_max [m]
    between consecutive configurations (by the bound |dq| . radii).

    Args:
        q_path: (K, 6) waypoints [rad], K >= 1.
        radii: (6,) motion radii [m] (the largest of `motion_radii` over the bodies).
        d_max: largest point displacement per step [m].

    Returns:
        (M, 6) configurations including every waypoint [rad].
    """
    q_path = np.asarray(q_path, dtype=float)
    if len(q_path) < 2:
        return q_path
    seg = np.diff(q_path, axis=0)
    n = np.maximum(1, np.ceil(np.abs(seg) @ radii / d_max).astype(int))
    pieces = [q_path[i] + np.outer(np.arange(n[i]) / n[i], seg[i]) for i in range(len(seg))]
    pieces.append(q_path[-1:])
    return np.concatenate(pieces)
