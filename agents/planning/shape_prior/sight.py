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

import math
import threading
from collections import OrderedDict
from collections.abc import Sequence
from typing import NamedTuple

import numpy as np
import trimesh

from agents.common.frames import rot_z
from agents.scanner import CameraModel
from agents.scanner.raycast import RayScene
from agents.scanner.visibility import visible_from_each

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

    All groups' meshes lie in one ray scene, each moved ``SPACING_M`` from the next (farther
    than a camera's segment to any sample reaches: no group occludes another), so every
    hypothesis a scan shows is cast in one pass (``visibility.visible_from_each``). Answers are
    kept for the last ``keep`` (group, yaw, pose) triples, since a session's estimate asks for
    the same scans after every scan. Thread-safe: the service estimates on several threads with
    one prior.

    Args:
        meshes: the prior's meshes and normals.
        points: (G, S, 3) the prior's samples in the yaw-0 frame [m].
        camera: the scanner model the masks were rendered with.
        keep: answers kept.
    """

    SPACING_M = 4.0  # > the working distance (1.1 m) + a part's reach twice over

    def __init__(
        self, meshes: PriorMeshes, points: np.ndarray, camera: CameraModel, keep: int = 4096
    ) -> None:
        self.meshes, self.points, self.camera, self.keep = meshes, points, camera, keep
        n = len(meshes.sizes)
        side = max(1, math.ceil(math.sqrt(n)))
        self._offsets = np.array([(self.SPACING_M * (g % side), self.SPACING_M * (g // side), 0.0)
                                  for g in range(n)])  # fmt: skip
        self._scene: RayScene | None = None
        self._answers: OrderedDict[bytes, np.ndarray] = OrderedDict()
        self._lock = threading.Lock()

    def shown(self, group: int, yaw_deg: float, T_object_camera: np.ndarray) -> np.ndarray:
        """(S / 8,) packed: the samples of group ``group`` turned by ``yaw_deg`` that one
        acquisition from ``T_object_camera`` (4x4, object frame [m]) measures."""
        return self.shown_many([(group, yaw_deg, T_object_camera)])[0]

    def shown_many(self, asked: Sequence[tuple[int, float, np.ndarray]]) -> list[np.ndarray]:
        """``shown`` of each (group, yaw [deg], camera pose), the ones not kept cast at once."""
        keys = [np.array([g, y]).tobytes() + np.asarray(T, dtype=np.float64).tobytes()
                for g, y, T in asked]  # fmt: skip
        with self._lock:
            found = {key: self._answers.get(key) for key in keys}
            todo = {key: a for key, a in zip(keys, asked, strict=True) if found[key] is None}
            if todo:
                for key, mask in zip(todo, self._cast(list(todo.values())), strict=True):
                    found[key] = mask
                    self._answers[key] = mask
                while len(self._answers) > self.keep:
                    self._answers.popitem(last=False)
            for key in keys:
                self._answers.move_to_end(key)
        return [found[key] for key in keys]

    def _cast(self, asked: list[tuple[int, float, np.ndarray]]) -> list[np.ndarray]:
        if self._scene is None:
            moved = [self.meshes.mesh(g) for g in range(len(self._offsets))]
            for mesh, offset in zip(moved, self._offsets, strict=True):
                mesh.vertices = mesh.vertices + offset
            self._scene = RayScene(trimesh.util.concatenate(moved))
        groups = np.array([g for g, _, _ in asked])
        poses = []
        for g, yaw, T in asked:
            unturned = rot_z(-yaw) @ np.asarray(T, dtype=np.float64)
            unturned[:3, 3] += self._offsets[g]
            poses.append(unturned)
        points = self.points[groups].astype(np.float64) + self._offsets[groups][:, None]
        seen = visible_from_each(self._scene, self.camera, np.stack(poses), points,
                                 self.meshes.normals[groups].astype(np.float64))  # fmt: skip
        return list(np.packbits(seen, axis=1))
