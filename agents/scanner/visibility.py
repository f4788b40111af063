"""The one set of visibility rules, shared by acquisition and coverage.

A surface point with outward normal n is measured from a camera pose when all hold:

1. frustum: it projects onto the (binned) sensor and lies in front of the camera;
2. range: its depth (optical z) is within the working distance [min, max];
3. incidence: the angle between n and the direction to the camera, and the angle between n and
   the direction to the projector, are both at most the incidence limit (this also rejects
   back faces);
4. line of sight: nothing (object or occluder) lies between the point and the camera, nor
   between the point and the projector.

The projector is assumed to light the whole camera frustum (its own field of view is not
modelled).
"""

from __future__ import annotations

import numpy as np

from agents.scanner.camera import CameraModel
from agents.scanner.raycast import RayScene

# Slack before a target point in line-of-sight tests: the point's own face is not an obstacle.
LOS_TOLERANCE_M = 1e-4


def camera_and_projector_origins(
    T_object_camera: np.ndarray, camera: CameraModel
) -> tuple[np.ndarray, np.ndarray]:
    """Camera and projector optical centres in the object frame [m], each (3,)."""
    T = np.asarray(T_object_camera, dtype=float)
    p_object_projector = T[:3, :3] @ camera.p_camera_projector + T[:3, 3]
    return T[:3, 3].copy(), p_object_projector


def visible(
    scene: RayScene,
    camera: CameraModel,
    T_object_camera: np.ndarray,
    p_object: np.ndarray,
    n_object: np.ndarray,
    check_camera_line_of_sight: bool = True,
) -> np.ndarray:
    """Which surface points the scanner measures from one camera pose.

    Args:
        scene: the ray scene of the object (and its occluders).
        camera: the camera model.
        T_object_camera: 4x4 camera pose in the object frame [m].
        p_object: (N, 3) surface points in the object frame [m].
        n_object: (N, 3) unit outward normals at those points.
        check_camera_line_of_sight: False when the points are already first hits of camera
            rays (acquisition), which makes the camera test redundant.

    Returns:
        (N,) bool mask of measured points.
    """
    T = np.asarray(T_object_camera, dtype=float)
    p_cam_o, p_proj_o = camera_and_projector_origins(T, camera)
    p_camera = np.einsum("ij,jk->ik", p_object - p_cam_o, T[:3, :3])  # einsum: no BLAS threads
    return _measured(scene, camera, p_camera, p_object, n_object, p_cam_o, p_proj_o,
                     check_camera_line_of_sight)  # fmt: skip


def visible_from_each(
    scene: RayScene,
    camera: CameraModel,
    T_object_cameras: np.ndarray,
    p_object: np.ndarray,
    n_object: np.ndarray,
) -> np.ndarray:
    """``visible`` for K camera poses at once, pose k for its own points k: one pass and one
    ray query for all (the shape prior's sight casts every hypothesis a scan shows together).

    Args:
        scene: the ray scene holding every pose's object.
        camera: the camera model.
        T_object_cameras: (K, 4, 4) camera poses in the object frame [m].
        p_object: (K, N, 3) surface points in the object frame [m].
        n_object: (K, N, 3) unit outward normals at those points.

    Returns:
        (K, N) bool mask of measured points.
    """
    T = np.asarray(T_object_cameras, dtype=float)
    p_object = np.asarray(p_object, dtype=float)
    k, n = p_object.shape[:2]
    origins = [camera_and_projector_origins(pose, camera) for pose in T]
    p_cam_o = np.stack([cam for cam, _ in origins])
    p_proj_o = np.stack([proj for _, proj in origins])
    rel = p_object - p_cam_o[:, None]
    R = T[:, None, :3, :3]  # (K, 1, 3, 3): three multiply-adds beat einsum's loop 5-fold here
    p_camera = sum(rel[..., i : i + 1] * R[..., i, :] for i in range(3))
    cam, proj = np.repeat(p_cam_o, n, axis=0), np.repeat(p_proj_o, n, axis=0)
    flat = _measured(scene, camera, p_camera.reshape(-1, 3), p_object.reshape(-1, 3),
                     np.asarray(n_object, dtype=float).reshape(-1, 3), cam, proj, True)  # fmt: skip
    return flat.reshape(k, n)


def _measured(
    scene: RayScene,
    camera: CameraModel,
    p_camera: np.ndarray,
    p_object: np.ndarray,
    n_object: np.ndarray,
    p_cam_o: np.ndarray,
    p_proj_o: np.ndarray,
    check_camera_line_of_sight: bool,
) -> np.ndarray:
    """The rules 1-4 on points already in the camera frame; the camera and projector origins
    are (3,) or one per point (N, 3)."""
    z = p_camera[:, 2]
    mask = (z >= camera.min_distance_m) & (z <= camera.max_distance_m)
    idx = np.flatnonzero(mask)
    u, v = camera.project(p_camera[idx])
    idx = idx[camera.in_image(u, v)]

    def at(origins: np.ndarray, rows: np.ndarray) -> np.ndarray:
        return origins[rows] if origins.ndim == 2 else origins

    cos_limit = np.cos(np.radians(camera.incidence_limit_deg))
    p, n = p_object[idx], n_object[idx]
    keep = (_cos_to(at(p_cam_o, idx), p, n) >= cos_limit) & (
        _cos_to(at(p_proj_o, idx), p, n) >= cos_limit)  # fmt: skip
    idx, p = idx[keep], p[keep]

    keep = scene.unobstructed(at(p_proj_o, idx), p, LOS_TOLERANCE_M)
    if check_camera_line_of_sight:
        sub = np.flatnonzero(keep)
        keep[sub] = scene.unobstructed(at(p_cam_o, idx[sub]), p[sub], LOS_TOLERANCE_M)
    out = np.zeros(len(p_object), dtype=bool)
    out[idx[keep]] = True
    return out


def _cos_to(origin: np.ndarray, p: np.ndarray, n: np.ndarray) -> np.ndarray:
    """Cosine between each normal and the direction from its point to `origin`."""
    to_origin = origin - p
    return np.einsum("ij,ij->i", to_origin, n) / np.linalg.norm(to_origin, axis=1)
