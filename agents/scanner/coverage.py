"""Surface coverage Psi: the area fraction of the object measured so far."""

from __future__ import annotations

import copy as _copy

import numpy as np
import trimesh

from agents.scanner.camera import CameraModel
from agents.scanner.errors import ScannerError
from agents.scanner.raycast import RayScene
from agents.scanner.visibility import visible


class Coverage:
    """Area-weighted surface samples and which of them the acquisitions have measured.

    The samples (uniform by area, seeded) and the ray scene are the immutable model, built once
    per mesh; the covered mask is the per-episode state (`reset` clears only that). Every sample
    stands for the same area, so Psi = 100 * covered / n_samples is the measured area fraction,
    exact up to the sampling density. Surface no pose can see (under the clamp, inside deep
    holes) stays in the denominator.

    Args:
        mesh: the object surface in the object frame [m].
        n_samples: number of surface samples (>= 1).
        seed: seed of the sampling.
        occluders: geometry that blocks rays but is not part of the object, or None.
        camera: the camera model; the default model when None.
        scene: a prebuilt `RayScene` of the same mesh and occluders to share, or None.
    """

    def __init__(
        self,
        mesh: trimesh.Trimesh,
        n_samples: int = 16384,
        seed: int = 0,
        occluders: trimesh.Trimesh | None = None,
        camera: CameraModel | None = None,
        scene: RayScene | None = None,
    ) -> None:
        if not isinstance(n_samples, int | np.integer) or n_samples < 1:
            raise ScannerError(f"n_samples = {n_samples!r} is out of range; allowed: integer >= 1")
        self.camera = CameraModel.load() if camera is None else camera
        if scene is not None and scene.n_object_faces != len(mesh.faces):
            raise ScannerError(
                f"scene has {scene.n_object_faces} object faces but the mesh has {len(mesh.faces)}:"
                " pass the RayScene built from this mesh"
            )
        self.scene = RayScene(mesh, occluders) if scene is None else scene
        points, face_ids = trimesh.sample.sample_surface(mesh, int(n_samples), seed=seed)
        self.points = np.asarray(points, dtype=float)
        self.face_ids = np.asarray(face_ids)
        self.normals = self.scene.face_normals[self.face_ids]
        for array in (self.points, self.face_ids, self.normals):
            array.setflags(write=False)
        self.covered = np.zeros(len(self.points), dtype=bool)

    @property
    def n_samples(self) -> int:
        """Number of surface samples."""
        return len(self.points)

    @property
    def percent(self) -> float:
        """Psi: the covered fraction of the surface area [%]."""
        return 100.0 * float(np.count_nonzero(self.covered)) / self.n_samples

    def visible_mask(self, T_object_camera: np.ndarray) -> np.ndarray:
        """Which samples one acquisition from this pose would measure; does not change state.

        Args:
            T_object_camera: 4x4 camera pose in the object frame [m].

        Returns:
            (n_samples,) bool mask.
        """
        return visible(self.scene, self.camera, T_object_camera, self.points, self.normals)

    def update(self, T_object_camera: np.ndarray) -> float:
        """Add one acquisition and return the newly covered area [%].

        Only samples not yet covered are tested.

        Args:
            T_object_camera: 4x4 camera pose in the object frame [m].

        Returns:
            The area newly covered by this acquisition [% of the surface].
        """
        todo = np.flatnonzero(~self.covered)
        seen = visible(
            self.scene, self.camera, T_object_camera, self.points[todo], self.normals[todo]
        )
        self.covered[todo[seen]] = True
        return 100.0 * float(np.count_nonzero(seen)) / self.n_samples

    def reset(self) -> None:
        """Forget all acquisitions; the samples and the scene are kept."""
        self.covered[:] = False

    def copy(self) -> Coverage:
        """An independent covered mask sharing the samples, camera and scene."""
        other = _copy.copy(self)
        other.covered = self.covered.copy()
        return other
