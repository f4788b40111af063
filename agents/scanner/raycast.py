"""One Embree scene per mesh: first hits and occlusion queries, cast through embreex directly."""

from __future__ import annotations

import importlib.util
from typing import NamedTuple

import numpy as np
import trimesh

from agents.scanner.errors import EmbreeMissingError


class Hits(NamedTuple):
    """First hits of a batch of rays.

    Attributes:
        t_m: (N,) distance along each unit ray to the first hit [m]; inf where nothing was hit.
        face_ids: (N,) index of the hit object face; -1 for a miss or a hit on an occluder.
        on_object: (N,) True where the first hit is on the object (not an occluder, not a miss).
    """

    t_m: np.ndarray
    face_ids: np.ndarray
    on_object: np.ndarray


def embree_available() -> bool:
    """Whether embreex (Embree's Python binding) can be imported."""
    return bool(trimesh.ray.has_embree) and importlib.util.find_spec("embreex") is not None


def require_embree() -> None:
    """Raise `EmbreeMissingError` unless Embree is available."""
    if not embree_available():
        raise EmbreeMissingError(
            "Embree is required for the scanner simulation (rays are ~50x slower without it): "
            "install the 'embreex' package (pip install embreex)"
        )


class RayScene:
    """An Embree BVH over an object mesh and optional occluders, built once and reused.

    Occluders (e.g. the clamp, in the object frame) block rays, but hits on them are never
    reported as object hits. Meshes are in metres, in the object frame.

    Args:
        mesh: the object surface.
        occluders: extra geometry that only blocks rays, in the same frame, or None.
    """

    def __init__(self, mesh: trimesh.Trimesh, occluders: trimesh.Trimesh | None = None) -> None:
        require_embree()
        from embreex import mesh_construction, rtcore_scene

        self.mesh = mesh
        self.occluders = occluders
        self.n_object_faces = len(mesh.faces)
        vertices = [np.asarray(mesh.vertices)]
        faces = [np.asarray(mesh.faces)]
        if occluders is not None and len(occluders.faces):
            faces.append(np.asarray(occluders.faces) + len(mesh.vertices))
            vertices.append(np.asarray(occluders.vertices))
        self._scene = rtcore_scene.EmbreeScene()
        # One geometry, object faces first: a primitive id >= n_object_faces is an occluder.
        mesh_construction.TriangleMesh(
            self._scene,
            np.ascontiguousarray(np.concatenate(vertices), dtype=np.float32),
            np.ascontiguousarray(np.concatenate(faces), dtype=np.int32),
        )
        self.face_normals = np.asarray(mesh.face_normals, dtype=float)

    def first_hits(self, origins: np.ndarray, directions: np.ndarray) -> Hits:
        """Cast rays and report their first hits.

        Args:
            origins: (N, 3) or (3,) ray origins [m].
            directions: (N, 3) unit ray directions.

        Returns:
            The first hits.
        """
        d = np.ascontiguousarray(directions, dtype=np.float32)
        out = self._scene.run(_origins(origins, len(d)), d, output=1)
        prim = out["primID"]
        t_m = out["tfar"].astype(float)
        t_m[prim < 0] = np.inf
        on_object = (prim >= 0) & (prim < self.n_object_faces)
        return Hits(t_m=t_m, face_ids=np.where(on_object, prim, -1), on_object=on_object)

    def unobstructed(self, origins: np.ndarray, targets: np.ndarray, tol_m: float) -> np.ndarray:
        """Whether the segments from the origins to the targets are free of any surface.

        A surface within `tol_m` of the target (the target's own face) does not count.

        Args:
            origins: (N, 3) or (3,) segment starts [m].
            targets: (N, 3) segment ends [m].
            tol_m: slack before each target [m].

        Returns:
            (N,) bool, True where nothing blocks the segment.
        """
        if len(targets) == 0:
            return np.zeros(0, dtype=bool)
        delta = np.asarray(targets, dtype=float) - origins
        dist = np.linalg.norm(delta, axis=1)
        d = np.ascontiguousarray(delta / dist[:, None], dtype=np.float32)
        o = _origins(origins, len(d))
        tfar = np.ascontiguousarray(np.maximum(dist - tol_m, 0.0), dtype=np.float32)
        # embreex's OCCLUDED query returns 0 for a blocked ray and -1 for a free one.
        return self._scene.run(o, d, dists=tfar, query="OCCLUDED") != 0


def _origins(origins: np.ndarray, n: int) -> np.ndarray:
    origins = np.asarray(origins, dtype=np.float32)
    if origins.ndim == 1:
        out = np.empty((n, 3), dtype=np.float32)
        out[:] = origins
        return out
    return np.ascontiguousarray(origins)
