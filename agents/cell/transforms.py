"""Small homogeneous-transform helpers [m, deg]."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np


def rot_z(angle_deg: float) -> np.ndarray:
    """4x4 rotation about z by angle_deg [deg]."""
    a = np.deg2rad(angle_deg)
    c, s = np.cos(a), np.sin(a)
    T = np.eye(4)
    T[:2, :2] = [[c, -s], [s, c]]
    return T


def pose_matrix(xyz: Sequence[float], rpy_deg: Sequence[float]) -> np.ndarray:
    """4x4 pose from a translation [m] and URDF roll-pitch-yaw (fixed x-y-z axes) [deg]."""
    r, p, y = np.deg2rad(rpy_deg)
    cr, sr, cp, sp, cy, sy = np.cos(r), np.sin(r), np.cos(p), np.sin(p), np.cos(y), np.sin(y)
    T = np.eye(4)
    T[:3, :3] = [
        [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
        [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
        [-sp, cp * sr, cp * cr],
    ]
    T[:3, 3] = xyz
    return T


def look_at(p_eye: np.ndarray, p_target: np.ndarray, up: np.ndarray) -> np.ndarray:
    """Optical-frame pose (z toward the target, x right, y down) of a camera at p_eye.

    Args:
        p_eye: camera centre [m].
        p_target: point the optical axis passes through [m], same frame.
        up: the frame's up direction; the image x axis is kept perpendicular to it.

    Returns:
        4x4 pose of the optical frame in the frame of the inputs.
    """
    z = np.asarray(p_target, float) - np.asarray(p_eye, float)
    z /= np.linalg.norm(z)
    x = np.cross(z, up)
    x /= np.linalg.norm(x)
    T = np.eye(4)
    T[:3, 0], T[:3, 1], T[:3, 2], T[:3, 3] = x, np.cross(z, x), z, p_eye
    return T
