"""Small homogeneous-transform helpers [m, deg]."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np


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
