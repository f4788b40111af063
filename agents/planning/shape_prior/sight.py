"""What a hypothesis' samples show from any camera pose: its part's mesh, ray cast.

Why: the prior's rendered masks say what each *candidate* view sees of a hypothesis. A planner
that scans off the candidates' grid (the PPO policies' continuous views) left the coverage
estimate with only what the cloud explains, 6.8 pp off in the median and an interval so wide
that its stop never fired (docs/results.md). The part-and-pose meshes the masks were rendered
from, kept with the prior, give the same visibility rules (``agents.scanner.visibility``) from
the scan's own pose: a hypothesis turned by yaw Y sees from camera pose T what the unturned
mesh sees from Rz(-Y) T. On the candidates the result is the rendered mask
(``tests/policies/test_prior_sight.py``).
"""

from __future__ import annotations

import threading
from collections import OrderedDict
from typing import NamedTuple

import numpy as np
import trimesh

from agents.common.frames import rot_z
from agents.scanner import CameraModel
from agents.scanner.raycast import RayScene
from agents.scanner.visibility import visible

__all__ = ["PriorMeshes", "PriorSight"]


class PriorMeshes(NamedTuple):
    """The part-and-pose meshes of a prior at its first sub-yaw turned back to yaw 0 (the frame
    of its ``points``), concatenated: ``vertices`` (sum V, 3) float32 [m], ``faces`` (sum F, 3)
    int32 (each group's from 0), ``sizes`` (G, 2) int64 (V, F of each group); and ``normals``
    (G, S, 3) float32, the outward normal at each of the prior's samples."""

    vertices: np.ndarray
    faces: np.ndarray
    sizes: np.ndarray
    normals: np.ndarray

    @classmethod
    def of(cls, meshes: list[trimesh.Trimesh], normals: np.ndarray) -> PriorMeshes:
        """Concatenate one mesh per group (their faces and vertices as they are)."""
        sizes = np.array([(len(m.vertices), len(m.faces)) for m in meshes], dtype=np.int64)
        vertices = np.concatenate([np.asarray(m.vertices, dtype=np.float32) for m in meshes])
        faces = np.concatenate([np.asarray(m.faces, dtype=np.int32) for m in meshes])
        return cls(vertices, faces, sizes, np.asarray(normals, dtype=np.float32))

    def mesh(self, group: int) -> trimesh.Trimesh:
        """Group ``group``'s mesh."""
        v0, f0 = self.sizes[:group].sum(axis=0) if group else (0, 0)
        nv, nf = self.sizes[group]
        return trimesh.Trimesh(self.vertices[v0 : v0 + nv].astype(np.float64),
                               self.faces[f0 : f0 + nf], process=False)  # fmt: skip

    def consistent(self, n_groups: int, n_samples: int) -> bool:
        """Whether the arrays fit a prior of ``n_groups`` groups of ``n_samples`` samples."""
        return (
            self.sizes.shape == (n_groups, 2)
            and self.vertices.shape == (int(self.sizes[:, 0].sum()), 3)
            and self.faces.shape == (int(self.sizes[:, 1].sum()), 3)
            and self.normals.shape == (n_groups, n_samples, 3)
            and all(
                len(f) == 0 or (f.min() >= 0 and f.max() < nv)
                for f, nv in zip(
                    np.split(self.faces, np.cumsum(self.sizes[:-1, 1])), self.sizes[:, 0],
                    strict=True,
                )
            )
        )


class PriorSight:
    """Which samples of a hypothesis a scan from any camera pose shows (packed as the masks).

    Scenes are built per group at first need (~10 ms each); answers are kept for the last
    ``keep`` (group, yaw, pose) triples, since a session's estimate asks for the same scans after
    every scan. Thread-safe: the service estimates on several threads with one prior.

    Args:
        meshes: the prior's meshes and normals.
        points: (G, S, 3) the prior's samples in the yaw-0 frame [m].
        camera: the scanner model the masks were rendered with.
        keep: answers kept.
    """

    def __init__(
        self, meshes: PriorMeshes, points: np.ndarray, camera: CameraModel, keep: int = 4096
    ) -> None:
        self.meshes, self.points, self.camera, self.keep = meshes, points, camera, keep
        self._scenes: dict[int, RayScene] = {}
        self._answers: OrderedDict[bytes, np.ndarray] = OrderedDict()
        self._lock = threading.Lock()

    def shown(self, group: int, yaw_deg: float, T_object_camera: np.ndarray) -> np.ndarray:
        """(S / 8,) packed: the samples of group ``group`` turned by ``yaw_deg`` that one
        acquisition from ``T_object_camera`` (4x4, object frame [m]) measures."""
        T = np.asarray(T_object_camera, dtype=np.float64)
        key = np.array([group, yaw_deg]).tobytes() + T.tobytes()
        with self._lock:
            found = self._answers.get(key)
            if found is not None:
                self._answers.move_to_end(key)
                return found
            scene = self._scenes.get(group)
            if scene is None:
                scene = self._scenes[group] = RayScene(self.meshes.mesh(group))
            unturned = rot_z(-yaw_deg) @ T
            seen = visible(scene, self.camera, unturned, self.points[group].astype(np.float64),
                           self.meshes.normals[group].astype(np.float64))  # fmt: skip
            found = np.packbits(seen)
            self._answers[key] = found
            if len(self._answers) > self.keep:
                self._answers.popitem(last=False)
        return found
