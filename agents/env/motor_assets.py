"""A part clamped in the simulated cell, with its scanner scene, coverage and ceiling."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import trimesh

from agents.cell import Cell
from agents.env.actions import T_turntable_object0, p_turntable_lookat
from agents.env.ceiling import coverable_mask
from agents.env.observation import p_object_centre
from agents.env.placement import NOMINAL, Placement
from agents.scanner import CameraModel, Coverage, RayScene

__all__ = ["MotorAssets"]


class MotorAssets:
    """A part clamped in the simulated cell: everything built once per motor and then reused.

    The ray-casting BVH (part + fixture as occluder), the coverage samples and their coverable
    ceiling, the collision body, and the look-at centre. The environment keeps one per motor and
    placement; the demo's simulated station uses the same record, so both measure coverage
    identically. A placement moves the part (and its jaws) before anything is built, so all of
    these follow it; the ceiling's cache key holds the placed samples and jaws.

    Args:
        mesh: the part in the object frame as written by motorgen [m].
        cell: the station; its object is set to the part (and left set).
        camera: the scanner model.
        n_samples: coverage samples on the part's surface.
        seed: seed of the coverage sampling.
        ceiling_dir: cache folder of the coverable ceiling (None: recompute).
        placement: how the part lies in the clamp (default: as written).
        coverable: the ceiling to use instead of computing it (``InspectEnv(ceiling=
            "unturned")``: the same part's with yaw 0; the samples correspond one to one, since
            a turn moves them without changing the seeded draw).
    """

    def __init__(
        self,
        mesh: trimesh.Trimesh,
        cell: Cell,
        camera: CameraModel,
        n_samples: int,
        seed: int,
        ceiling_dir: Path | None,
        placement: Placement = NOMINAL,
        coverable: np.ndarray | None = None,
    ) -> None:
        self.placement = placement
        mesh = placement.apply(mesh)
        cell.set_object(mesh=mesh, T_object_clamp=placement.T_object_clamp)
        self.body = cell.object_body
        fixture = cell.fixture_mesh_object()
        self.mesh = mesh
        self.scene = RayScene(mesh, occluders=fixture)
        self.coverage = Coverage(
            mesh, n_samples=n_samples, seed=seed, camera=camera, scene=self.scene
        )
        self.p_object_centre = p_object_centre(mesh.vertices)
        self.p_turntable_lookat = p_turntable_lookat(cell, self.p_object_centre)
        if coverable is None:
            coverable = coverable_mask(
                self.coverage, fixture, T_turntable_object0(cell), self.p_turntable_lookat,
                ceiling_dir,
            )  # fmt: skip
        self.coverable = coverable
        self.n_coverable = max(int(np.count_nonzero(self.coverable)), 1)

    def psi(self, basis: str) -> float:
        """Coverage [%] against the whole surface or against the coverable ceiling."""
        if basis == "surface":
            return self.coverage.percent
        hit = np.count_nonzero(self.coverage.covered & self.coverable)
        return 100.0 * hit / self.n_coverable
