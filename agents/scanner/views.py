"""Camera poses: look-at, and the spherical view sector around the turntable."""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from agents.scanner.errors import ScannerError


class SectorView(NamedTuple):
    """One view of the sector, with the pose it gives in the object frame.

    Attributes:
        phi_deg: azimuth in the turntable xy plane from +x [deg].
        theta_deg: polar angle from the turntable +z [deg].
        r_m: distance from the look-at point [m].
        table_deg: turntable angle [deg].
        T_object_camera: 4x4 camera pose in the object frame [m].
    """

    phi_deg: float
    theta_deg: float
    r_m: float
    table_deg: float
    T_object_camera: np.ndarray


def look_at(
    p_eye: np.ndarray, p_target: np.ndarray, up: np.ndarray = (0.0, 0.0, 1.0)
) -> np.ndarray:
    """Pose of an optical camera frame (z forward, x right, y down) at `p_eye` facing `p_target`.

    Args:
        p_eye: (3,) camera centre [m].
        p_target: (3,) point on the optical axis [m].
        up: (3,) world direction that appears up in the image (image y points against it).

    Returns:
        4x4 T_frame_camera, in the frame the inputs are given in.
    """
    z = np.asarray(p_target, dtype=float) - np.asarray(p_eye, dtype=float)
    norm = np.linalg.norm(z)
    if norm < 1e-9:
        raise ScannerError("look_at: p_eye and p_target coincide")
    z /= norm
    x = np.cross(z, np.asarray(up, dtype=float))
    if np.linalg.norm(x) < 1e-9:
        raise ScannerError("look_at: the viewing direction is parallel to `up`")
    x /= np.linalg.norm(x)
    T = np.eye(4)
    T[:3, 0], T[:3, 1], T[:3, 2], T[:3, 3] = x, np.cross(z, x), z, p_eye
    return T


def rot_z(deg: float) -> np.ndarray:
    """4x4 rotation about z by `deg` [deg]."""
    c, s = np.cos(np.radians(deg)), np.sin(np.radians(deg))
    T = np.eye(4)
    T[:2, :2] = [[c, -s], [s, c]]
    return T


def T_turntable_camera(
    phi_deg: float, theta_deg: float, r_m: float, p_turntable_target: np.ndarray
) -> np.ndarray:
    """Camera on a sphere of radius r around the look-at point, looking at it, roll fixed.

    Args:
        phi_deg: azimuth in the turntable xy plane from +x [deg] (90 = the robot's side).
        theta_deg: polar angle from +z [deg].
        r_m: radius [m].
        p_turntable_target: (3,) look-at point in the turntable frame [m].

    Returns:
        4x4 T_turntable_camera.
    """
    phi, theta = np.radians(phi_deg), np.radians(theta_deg)
    direction = np.array([np.sin(theta) * np.cos(phi), np.sin(theta) * np.sin(phi), np.cos(theta)])
    target = np.asarray(p_turntable_target, dtype=float)
    return look_at(target + r_m * direction, target)


def sector_views(
    phis_deg: np.ndarray,
    thetas_deg: np.ndarray,
    rs_m: np.ndarray,
    tables_deg: np.ndarray,
    T_turntable_object0: np.ndarray,
    p_turntable_target: np.ndarray,
) -> list[SectorView]:
    """Every combination of sector coordinates and table angle, as object-frame camera poses.

    The table angle rotates the object about the turntable z axis:
    T_turntable_object(deg) = Rz(deg) @ T_turntable_object0.

    Args:
        phis_deg: azimuths [deg].
        thetas_deg: polar angles [deg].
        rs_m: radii [m].
        tables_deg: turntable angles [deg].
        T_turntable_object0: 4x4 object pose on the table at angle 0 [m].
        p_turntable_target: (3,) look-at point in the turntable frame [m].

    Returns:
        The views.
    """
    views = []
    for table in tables_deg:
        T_object_turntable = np.linalg.inv(rot_z(table) @ np.asarray(T_turntable_object0))
        for phi in phis_deg:
            for theta in thetas_deg:
                for r in rs_m:
                    T = T_object_turntable @ T_turntable_camera(phi, theta, r, p_turntable_target)
                    views.append(SectorView(float(phi), float(theta), float(r), float(table), T))
    return views
